# The `thixodem` executable: command-line wiring only. CLI11 is heavy to compile, so each
# subcommand family is its own translation unit.
add_executable(thixodem
  main.cpp
  cmd_kinetics.cpp
  cmd_verify.cpp
  cmd_bench_kinetics.cpp
  cmd_dem.cpp
  cmd_bench_dem.cpp
  cmd_run.cpp
  cmd_calibrate.cpp
)
target_link_libraries(thixodem PRIVATE
  thixodem_kinetics thixodem_dem thixodem_coupling thixodem_io thixodem_driver thixodem_bench_support
  CLI11::CLI11 thixodem_warnings)
# Bundled scenes are found relative to the source tree when run from a build directory.
target_compile_definitions(thixodem PRIVATE THIXODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
