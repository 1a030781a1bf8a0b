// `thixodem run SCENE.toml [-o DIR] [--threads N] [--rest-min LIST] [--restart DIR] [-q]`
//
// A coupled run (docs/COUPLING.md): one lab test of the paper on one sample, the kinetics and
// the DEM feeding each other at every macro step. `test = "viscometer"`: the B-type viscometer's
// torque–speed hysteresis loops at the scene's rest times (Figs 7–10). `test = "flow-table"`: the
// flow table's spread at each test time, a fresh cone each (Figs 2–3, Table 1;
// driver/flowtable_run.hpp): DIR/summary.json, DIR/rest-<t>min/ (the DEM's outputs, the spread's
// series flowtable.csv, checkpoint.h5, outcome.json) and DIR/topview.png
// (validation/plot_flowtable.py).
//
// Prints the set-up (particles, time step, geometry, settling or its cache), a line per speed
// level (torque, shear rate, DEM window, ETA), the torque table and the loop areas at the end;
// writes DIR/summary.json, DIR/coupled.csv (one row per work unit: rest, macro step, level end)
// and DIR/loops.png (validation/plot_loops.py with Debian's matplotlib, when present).
//
// Outputs, checkpoints and restart: driver/coupled_run.hpp. Exit status: 0 done; 2 bad input
// (scene, options, an unusable checkpoint) before anything is written; 130 / 143 interrupted by
// SIGINT / SIGTERM (a checkpoint of the state reached is written: --restart DIR continues it);
// 1 a NaN/Inf fault in the DEM (the outputs so far are kept, status "faulted") or an internal
// error.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "app/commands.hpp"
#include "app/text_format.hpp"
#include "app/stop_signals.hpp"
#include "driver/coupled_run.hpp"
#include "driver/flowtable_run.hpp"
#include "driver/viscometer_report.hpp"
#include "io/input_error.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;

struct RunArgs {
  std::string scene;
  std::optional<std::string> out_dir;
  std::optional<int> threads;
  std::string rest_min;
  std::string restart;
  bool quiet = false;
};

// The main job's scene when none is given: a reduced viscometer demo.
fs::path default_scene() { return fs::path(THIXODEM_SOURCE_DIR) / "scenes" / "demo-viscometer.toml"; }

std::string list_text(const std::vector<double>& v) {
  std::string s;
  char b[32];
  for (double x : v) {
    std::snprintf(b, sizeof b, "%s%g", s.empty() ? "" : ", ", x);
    s += b;
  }
  return s;
}


// validation/plot_loops.py beside the sources, run by Debian's python3 (the one with
// matplotlib); a missing interpreter or plotting library is a note, not a failure.
void plot_loops(const fs::path& summary, bool quiet) {
  const fs::path script = fs::path(THIXODEM_SOURCE_DIR) / "validation" / "plot_loops.py";
  if (!fs::exists(script) || !fs::exists("/usr/bin/python3")) {
    if (!quiet) std::cerr << "loops.png not drawn: " << script << " or /usr/bin/python3 missing\n";
    return;
  }
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + summary.string() +
                          "'" + (quiet ? " > /dev/null" : "");
  if (std::system(cmd.c_str()) != 0 && !quiet)
    std::cerr << "loops.png not drawn (python3-matplotlib missing? .ci/deps installs it)\n";
}

// validation/plot_flowtable.py: the top view of each test's final deposit (topview.png).
void plot_topview(const fs::path& summary, bool quiet) {
  const fs::path script = fs::path(THIXODEM_SOURCE_DIR) / "validation" / "plot_flowtable.py";
  if (!fs::exists(script) || !fs::exists("/usr/bin/python3")) {
    if (!quiet) std::cerr << "topview.png not drawn: " << script << " or /usr/bin/python3 missing\n";
    return;
  }
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + summary.string() +
                          "'" + (quiet ? " > /dev/null 2>&1" : "");
  if (std::system(cmd.c_str()) != 0 && !quiet)
    std::cerr << "topview.png not drawn (python3-matplotlib or h5py missing? .ci/deps installs them)\n";
}

int run_flow_table_command(const RunArgs& a, const io::CoupledScene& scene, const fs::path& scene_file) {
  driver::FlowTableRunOptions o;
  const fs::path dir = a.out_dir            ? fs::path(*a.out_dir)
                       : !a.restart.empty() ? fs::path(a.restart)
                                            : fs::path("out") / scene.name;
  o.dir = dir;
  if (!a.restart.empty()) o.restart_from = fs::path(a.restart);
  o.stop_requested = &stop_signal;
  if (!a.quiet) {
    o.log = [](const std::string& line) { std::cerr << line << std::endl; };
    std::cout << "scene " << scene.name << " (" << scene.source_name << "): flow table, series "
              << (scene.series ? std::to_string(*scene.series) : std::string("custom")) << ", "
              << scene.sample.particles << " particles, test times " << list_text(scene.rest_min)
              << " min (a fresh cone each), " << scene.drops.count << " table drops, "
              << io::to_string(scene.shear_model) << " kinetics" << std::endl;
  }
  const driver::FlowTableRunResult r = driver::run_flow_table_run(scene, o);
  if (r.interrupted) {
    std::cerr << "thixodem: interrupted (signal " << static_cast<int>(stop_signal)
              << "): the outputs so far and the checkpoint " << r.checkpoint.string()
              << " written; continue with: thixodem run " << scene_file.string() << " --restart "
              << dir.string() << (a.threads ? " --threads " + std::to_string(*a.threads) : std::string())
              << (a.rest_min.empty() ? std::string() : " --rest-min " + a.rest_min) << "\n";
    return 128 + static_cast<int>(stop_signal);
  }
  if (r.faulted) {
    std::cerr << "thixodem: the run stopped: " << r.fault_message << "\n"
              << "thixodem: the outputs so far are kept with status \"faulted\"; the last checkpoint is "
              << r.checkpoint.string() << "\n";
    return 1;
  }
  if (!a.quiet) {
    std::cout << "rest (min)  spread (mm)  x (mm)   y (mm)   Table 1 (mm)  at rest  DEM s   wall s\n";
    for (const driver::FlowTableOutcome& t : r.tests) {
      const auto paper = driver::table1_diameter_mm(scene.series, t.rest_min);
      char b[200];
      std::snprintf(b, sizeof b, "%10g  %11.1f  %7.1f  %7.1f  %12s  %7s  %6.2f  %7.1f\n", t.rest_min,
                    t.spread_diameter_mm, t.diameters_mm[0], t.diameters_mm[1],
                    paper ? g(*paper).c_str() : "-", t.came_to_rest ? "yes" : "NO", t.dem_time_s, t.wall_s);
      std::cout << b;
    }
  }
  std::cout << std::flush;  // the table before the plotting script's line
  plot_topview(r.summary, a.quiet);
  if (!a.quiet)
    std::cout << "wrote " << r.summary.string() << ", " << (dir / "topview.png").string() << " and per test "
              << (dir / "rest-<t>min").string() << "/ (flowtable.csv, dem.h5 + dem.xdmf) in "
              << duration_text(r.info.wall_s) << std::endl;
  return 0;
}

int run_command(const RunArgs& a) {
  const StopOnSignals signals;  // from the start: a signal during the set-up stops at the first unit
  const fs::path scene_file = a.scene.empty() ? default_scene() : fs::path(a.scene);
  io::CoupledScene scene = io::read_coupled_scene(scene_file);
  if (!a.rest_min.empty()) {
    scene.rest_min = io::parse_rest_min_list(a.rest_min);
    if (const std::string why = io::rest_times_problem(scene); !why.empty())
      throw io::InputError("--rest-min", std::nullopt, "rest-min", why);
  }
  if (a.threads) scene.threads = *a.threads;
  if (a.out_dir && a.out_dir->empty())
    throw io::InputError("-o", std::nullopt, "output", "expected an output directory, got an empty name");
  if (scene.test == io::CoupledTest::flow_table) return run_flow_table_command(a, scene, scene_file);
  driver::CoupledRunOptions o;
  o.dir = a.out_dir               ? fs::path(*a.out_dir)
          : !a.restart.empty()    ? fs::path(a.restart)
                                  : fs::path("out") / scene.name;
  if (!a.restart.empty()) o.restart_from = fs::path(a.restart);
  o.stop_requested = &stop_signal;
  std::size_t levels_done = 0;
  const std::size_t total_levels = (2 * scene.protocol.up_rpm.size() - 1) * scene.rest_min.size();
  const auto loop0 = std::chrono::steady_clock::now();
  if (!a.quiet) {
    o.log = [](const std::string& line) { std::cerr << line << std::endl; };
    std::cout << "scene " << scene.name << " (" << scene.source_name << "): viscometer, series "
              << (scene.series ? std::to_string(*scene.series) : std::string("custom")) << ", "
              << scene.sample.particles << " particles, test times " << list_text(scene.rest_min)
              << " min, " << io::to_string(scene.shear_model) << " kinetics ("
              << (scene.kinetics.units == kinetics::UnitReading::si ? "si" : "paper-table")
              << " units)" << std::endl;
    o.after_unit = [&](const driver::ViscometerRow& row) {
      if (row.kind != driver::UnitKind::level_end) return true;
      ++levels_done;
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop0).count();
      std::cout << "rest " << g(row.rest_min) << " min, " << g(row.rpm, 3) << " rpm "
                << driver::to_string(row.direction) << ": torque " << g(std::abs(row.torque_Nm) * 1e6)
                << " uN m, shear rate " << g(row.macro.shear_rate_dem_per_s, 3) << " 1/s (2w = "
                << g(row.shear_rate_analytic_per_s, 3) << "), x_f " << g(row.macro.x_f, 5)
                << ", bonds " << row.macro.bonds << ", clumps " << row.macro.clumps << "  ["
                << levels_done << "/" << total_levels << " levels, ETA "
                << duration_text(el / static_cast<double>(levels_done) *
                                 static_cast<double>(total_levels - std::min(levels_done, total_levels)))
                << "]" << std::endl;
      return true;
    };
  }
  const driver::CoupledRunResult r = driver::run_viscometer(scene, o);
  if (r.interrupted) {
    std::cerr << "thixodem: interrupted (signal " << static_cast<int>(stop_signal)
              << "): the outputs so far and the checkpoint " << r.checkpoint.string()
              << " written; continue with: thixodem run " << scene_file.string() << " --restart "
              << o.dir.string() << " --threads " << (r.info.threads > 0 ? r.info.threads : scene.threads)
              << " (the same thread count continues bit for bit)\n";
    return 128 + static_cast<int>(stop_signal);
  }
  if (r.faulted) {
    std::cerr << "thixodem: the run stopped: " << r.fault_message << "\n"
              << "thixodem: " << (o.dir / "dem.h5").string()
              << " written with status \"faulted\"; the last checkpoint is " << r.checkpoint.string() << "\n";
    return 1;
  }
  if (!a.quiet) std::cout << driver::viscometer_torque_table(r.tests);
  plot_loops(r.summary, a.quiet);
  if (!a.quiet)
    std::cout << "wrote " << r.summary.string() << ", " << (o.dir / "coupled.csv").string() << ", "
              << (o.dir / "dem.h5").string() << " (+ dem.xdmf for ParaView) in "
              << duration_text(r.info.wall_s) << std::endl;
  return 0;
}

}  // namespace

void add_run_command(CLI::App& root, int& exit_code) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = root.add_subcommand(
      "run", "a coupled kinetics-DEM run of a lab test (test = \"viscometer\" or \"flow-table\"): docs/COUPLING.md");
  cmd->add_option("scene", args->scene,
                  "coupled scene (TOML; docs/COUPLING.md); default scenes/demo-viscometer.toml, a "
                  "reduced viscometer loop of a few minutes")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->out_dir, "output directory (default: out/<scene name>)");
  cmd->add_option("--threads", args->threads, "DEM threads (0 = all cores)")->check(CLI::Range(0, 64));
  cmd->add_option("--rest-min", args->rest_min, "test times: accumulated rest in minutes, e.g. 0,5,10");
  cmd->add_option("--restart", args->restart, "continue the run whose output directory is DIR");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress output");
  cmd->callback([args, &exit_code] { exit_code = run_command(*args); });
}

}  // namespace thixodem::app
