#pragma once
// The subcommands of `thixodem`, one registration function per file (cmd_*.cpp), so that each
// engine's command-line surface lives next to nothing else. Each callback stores its exit status
// in `exit_code`; bad input is reported by throwing io::InputError (mapped to exit status 2 in
// main.cpp).
namespace CLI {
class App;
}

namespace thixodem::app {

// `thixodem kinetics ...` and `thixodem kinetics point ...`       (cmd_kinetics.cpp)
void add_kinetics_command(CLI::App& root, int& exit_code);
// `thixodem verify eq12 ...`                                      (cmd_verify.cpp)
void add_verify_command(CLI::App& root, int& exit_code);
// `thixodem bench kinetics ...`                                   (cmd_bench_kinetics.cpp)
void add_bench_kinetics_command(CLI::App& bench, int& exit_code);
// `thixodem dem ...` (run a DEM scene)                            (cmd_dem.cpp)
void add_dem_command(CLI::App& root, int& exit_code);
// `thixodem run ...` (a coupled kinetics-DEM run of a lab test)   (cmd_run.cpp)
void add_run_command(CLI::App& root, int& exit_code);
// `thixodem calibrate ...` (free scene values fitted to targets)  (cmd_calibrate.cpp)
void add_calibrate_command(CLI::App& root, int& exit_code);
// `thixodem bench dem ...`                                        (cmd_bench_dem.cpp)
void add_bench_dem_command(CLI::App& bench, int& exit_code);

}  // namespace thixodem::app
