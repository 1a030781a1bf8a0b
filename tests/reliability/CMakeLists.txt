# The reliability classes (docs/RELIABILITY.md), one regression test or more per class: write
# failures (a full disk: checked writes, exit 1 naming the file, nothing incomplete under a final
# name, stale temporaries removed), the numerical domains of the DEM and coupled scenes, no
# non-finite number in an output marked complete, names that collide after sanitising, the
# command line's messages, a damaged checkpoint refused at restore, the seal of every HDF5 file. Seconds in all.
add_executable(test_reliability
  test_write_failures.cpp
  test_dem_domain.cpp
  test_coupled_domain.cpp
  test_messages.cpp
  test_sealed_files.cpp
)
target_link_libraries(test_reliability PRIVATE thixodem_driver thixodem_io thixodem_dem Catch2::Catch2WithMain
                                               thixodem_warnings)
target_compile_definitions(test_reliability PRIVATE
  THIXODEM_EXE="$<TARGET_FILE:thixodem>"
  THIXODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_reliability thixodem)
catch_discover_tests(test_reliability TEST_PREFIX "reliability: "
                     PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive;OMP_NUM_THREADS=1")
