# libFuzzer targets over the input readers and the checkpoint restore (docs/RELIABILITY.md).
#  - THIXODEM_FUZZ=ON (clang; every target then carries ASan + UBSan): the fuzzers fuzz_<name>,
#    run for a bounded time by fuzz/run.sh, never by ctest.
#  - Every build with tests: fuzz_<name>_replay runs the same entry point once over each input of
#    the committed corpus fuzz/corpus/<name>/ (seeds from scenes/, the fuzzers' merged corpus,
#    and every finding), a test of a few seconds.
set(THIXODEM_FUZZ_TARGETS fuzz_kinetics_scenario fuzz_dem_scene fuzz_coupled_scene fuzz_checkpoint)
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
    # under THIXODEM_SANITIZE a damaged file's huge allocations inside libhdf5 fail as a plain
    # malloc would (the reader's address-space cap is off under ASan)
    set_tests_properties("fuzz corpus: ${target} ends every committed input in a result or an input error"
                         PROPERTIES ENVIRONMENT "ASAN_OPTIONS=allocator_may_return_null=1:max_allocation_size_mb=4096;OMP_NUM_THREADS=1")
  endif()
endforeach()
