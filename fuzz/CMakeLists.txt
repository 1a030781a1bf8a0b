# libFuzzer targets over the input readers and the checkpoint restore (docs/RELIABILITY.md).
#  - THIXODEM_FUZZ=ON (clang; every target then carries ASan + UBSan): the fuzzers fuzz_<name>,
#    run for a bounded time by fuzz/run.sh, never by ctest.
#  - Every build with tests: fuzz_<name>_replay runs the same entry point once over each input of
#    the committed corpus fuzz/corpus/<name>/ (seeds from scenes/, the fuzzers' merged corpus,
#    and every finding), a test of a few seconds.
set(THIXODEM_FUZZ_TARGETS fuzz_kinetics_scenario fuzz_dem_scene fuzz_coupled_scene fuzz_checkpoint)
set(THIXODEM_FUZZ_REPLAY_ENV
    "ASAN_OPTIONS=allocator_may_return_null=1:max_allocation_size_mb=4096"
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0"
    "OMP_NUM_THREADS=1")
foreach(target ${THIXODEM_FUZZ_TARGETS})
  if(THIXODEM_FUZZ)
    add_executable(${target} ${target}.cpp)
    target_link_libraries(${target} PRIVATE thixodem_io thixodem_warnings)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endif()
  if(BUILD_TESTING)
    add_executable(${target}_replay ${target}.cpp replay_main.cpp)
    target_link_libraries(${target}_replay PRIVATE thixodem_io thixodem_warnings)
    add_test(NAME "fuzz corpus: ${target} ends every committed input in a result or an input error"
             COMMAND ${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    # under THIXODEM_SANITIZE a huge allocation fails as a plain malloc would (the reader's
    # address-space cap is off under ASan), and LeakSanitizer skips what libhdf5 itself leaks
    # when it fails to open a file (fuzz/lsan.supp): for the checkpoint target's resealed mode
    # (fuzz/run.sh), where damaged HDF5 files pass the seal
    set_tests_properties("fuzz corpus: ${target} ends every committed input in a result or an input error"
                         PROPERTIES ENVIRONMENT "${THIXODEM_FUZZ_REPLAY_ENV}")
  endif()
endforeach()
if(BUILD_TESTING)
  # the checkpoint target reads its inputs from memory; this holds that reader to the file
  # reader of `thixodem dem --restart` on the same corpus (same acceptance, state and messages)
  add_executable(checkpoint_image_agreement checkpoint_image_agreement.cpp)
  target_link_libraries(checkpoint_image_agreement PRIVATE thixodem_io thixodem_warnings)
  set(agreement_test "fuzz corpus: fuzz_checkpoint read from memory and from its file gives the same checkpoint or the same error")
  add_test(NAME "${agreement_test}" COMMAND checkpoint_image_agreement ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_checkpoint)
  set_tests_properties("${agreement_test}" PROPERTIES ENVIRONMENT "${THIXODEM_FUZZ_REPLAY_ENV}")
endif()
