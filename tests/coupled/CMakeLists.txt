add_executable(test_coupled test_viscometer_analysis.cpp test_coupled_sample.cpp test_coupled_restart.cpp test_scene_coupled.cpp test_coupled_hard_cases.cpp test_run_command.cpp test_settle_numerics.cpp test_flowtable.cpp)
target_link_libraries(test_coupled PRIVATE thixodem_driver Catch2::Catch2WithMain thixodem_warnings)
catch_discover_tests(test_coupled TEST_PREFIX "coupled: ")
target_compile_definitions(test_coupled PRIVATE THIXODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              THIXODEM_EXE="$<TARGET_FILE:thixodem>")
add_dependencies(test_coupled thixodem)  # the end-to-end cases run the executable
