# Command-line tests: the TOML reader and the kinetics scenario format used directly (every
# bad-input class names file, line, key and expectation), the output writer, and end-to-end runs
# of the built `thixodem` binary (exit status, no partial output, JSON keys, --help/--version).
add_executable(test_cli
  test_toml_reader.cpp
  test_scenario_kinetics.cpp
  test_kinetics_output.cpp
  test_cli_end_to_end.cpp
)
target_link_libraries(test_cli PRIVATE thixodem_io thixodem_kinetics Catch2::Catch2WithMain
                                       thixodem_warnings)
target_compile_definitions(test_cli PRIVATE
  THIXODEM_EXE="$<TARGET_FILE:thixodem>"
  THIXODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The end-to-end cases run the executable: build it first.
add_dependencies(test_cli thixodem)
catch_discover_tests(test_cli TEST_PREFIX "cli: ")
