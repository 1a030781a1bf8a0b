# The calibration and its ensembles: scene-text edits, the calibration file's errors, the
# optimiser loop on an analytic objective, the evaluation cache (resume without repeating a
# run), a kinetics calibration with a known answer; and `thixodem calibrate` with 1 rank and
# with `mpirun -n 2`, which must give the same numbers bit for bit.
add_executable(test_calibration test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE thixodem_driver Catch2::Catch2WithMain thixodem_warnings)
target_compile_definitions(test_calibration PRIVATE THIXODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_calibration TEST_PREFIX "calibration: ")

find_program(THIXODEM_MPIRUN NAMES mpirun mpiexec)
add_test(NAME "calibration: thixodem calibrate gives the same results with 1 rank and with mpirun -n 2"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/same_results_1_and_2_ranks.sh $<TARGET_FILE:thixodem>
                 ${PROJECT_SOURCE_DIR}/scenes/examples/calibrate-kinetics.toml "${THIXODEM_MPIRUN}"
                 ${CMAKE_CURRENT_BINARY_DIR}/ranks "$<BOOL:${THIXODEM_WITH_MPI}>")
set_tests_properties("calibration: thixodem calibrate gives the same results with 1 rank and with mpirun -n 2"
                     PROPERTIES SKIP_RETURN_CODE 77)
thixodem_test_timeout("calibration: thixodem calibrate gives the same results with 1 rank and with mpirun -n 2" 120)
add_test(NAME "calibration: the small flow-table calibration writes the same calibrated values with 1 rank and with mpirun -n 2"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/same_results_1_and_2_ranks.sh $<TARGET_FILE:thixodem>
                 ${PROJECT_SOURCE_DIR}/scenes/examples/calibrate-small.toml "${THIXODEM_MPIRUN}"
                 ${CMAKE_CURRENT_BINARY_DIR}/ranks-flowtable "$<BOOL:${THIXODEM_WITH_MPI}>")
set_tests_properties("calibration: the small flow-table calibration writes the same calibrated values with 1 rank and with mpirun -n 2"
                     PROPERTIES SKIP_RETURN_CODE 77)
thixodem_test_timeout("calibration: the small flow-table calibration writes the same calibrated values with 1 rank and with mpirun -n 2" 600)
add_test(NAME "calibration: thixodem calibrate reruns nothing it finished and refuses bad input with exit status 2"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_cli.sh $<TARGET_FILE:thixodem>
                 ${PROJECT_SOURCE_DIR}/scenes/examples/calibrate-kinetics.toml ${CMAKE_CURRENT_BINARY_DIR}/cli)
thixodem_test_timeout("calibration: thixodem calibrate reruns nothing it finished and refuses bad input with exit status 2" 120)
add_test(NAME "calibration: a calibration killed with SIGKILL (one process, one of two MPI ranks) reruns only its unfinished runs"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_and_resume.sh $<TARGET_FILE:thixodem>
                 ${PROJECT_SOURCE_DIR}/scenes/dem/settle.toml ${CMAKE_CURRENT_BINARY_DIR}/kill "${THIXODEM_MPIRUN}"
                 "$<BOOL:${THIXODEM_WITH_MPI}>")
thixodem_test_timeout("calibration: a calibration killed with SIGKILL (one process, one of two MPI ranks) reruns only its unfinished runs" 300)

# Under LeakSanitizer, Open MPI's own allocations at MPI_Init that it never frees (libmpi, and
# its MCA components, which are unloaded at MPI_Finalize so their frames have no module name)
# would fail every test that starts ranks: suppressed by library, with full stacks so that every
# such leak has a frame in libmpi or libopen-pal / libopen-rte (tests/support/lsan_openmpi.supp).
if(THIXODEM_SANITIZE)
  foreach(t "calibration: thixodem calibrate gives the same results with 1 rank and with mpirun -n 2"
            "calibration: the small flow-table calibration writes the same calibrated values with 1 rank and with mpirun -n 2"
            "calibration: a calibration killed with SIGKILL (one process, one of two MPI ranks) reruns only its unfinished runs")
    set_tests_properties("${t}" PROPERTIES ENVIRONMENT
      "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/support/lsan_openmpi.supp:fast_unwind_on_malloc=0:print_suppressions=0")
  endforeach()
endif()
