// `thixodem run SCENE.toml [-o DIR] [--threads N] [--rest-min LIST] [--restart DIR] [-q]`
//
// A coupled run (docs/COUPLING.md): one lab test of the paper on one sample, the kinetics and
// the DEM feeding each other at every macro step. `test = "viscometer"`: the B-type viscometer's
// torque–speed hysteresis loops at the scene's rest times (Figs 7–10).
//
// Prints the set-up (particles, time step, geometry, settling or its cache), a line per speed
// level (torque, shear rate, DEM window, ETA), the torque table and the loop areas at the end;
// writes DIR/summary.json, DIR/coupled.csv (one row per work unit: rest, macro step, level end)
// and DIR/loops.png (validation/plot_loops.py with Debian's matplotlib, when present).
//
// Exit status: 0 done; 2 bad input (scene, options) before anything runs; 1 an internal error.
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
#include "driver/viscometer_report.hpp"
#include "driver/viscometer_run.hpp"
#include "driver/viscometer_sample.hpp"
#include "io/atomic_file.hpp"
#include "io/input_error.hpp"
#include "io/scene_coupled.hpp"
#include "io/table.hpp"

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;

struct RunArgs {
  std::string scene;
  std::string out_dir;
  std::optional<int> threads;
  std::string rest_min;
  std::string restart;
  bool quiet = false;
};

std::string g(double x, int digits = 4) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, x);
  return b;
}

std::string duration_text(double s) {
  char b[48];
  if (!std::isfinite(s)) return "?";
  if (s < 60.0)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else
    std::snprintf(b, sizeof b, "%d min %02d s", static_cast<int>(s / 60.0),
                  static_cast<int>(std::fmod(s, 60.0)));
  return b;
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

int run_command(const RunArgs& a) {
  const auto wall0 = std::chrono::steady_clock::now();
  io::CoupledScene scene = io::read_coupled_scene(a.scene);
  if (!a.rest_min.empty()) {
    scene.rest_min = io::parse_rest_min_list(a.rest_min);
    if (const std::string why = io::rest_times_problem(scene); !why.empty())
      throw io::InputError("--rest-min", std::nullopt, "rest-min", why);
  }
  if (a.threads) scene.threads = *a.threads;
  const fs::path dir = a.out_dir.empty() ? fs::path("out") / scene.name : fs::path(a.out_dir);
  if (!a.restart.empty())
    throw io::InputError("--restart", std::nullopt, "restart",
                         "restarting a coupled run is not available in this build");

  driver::CoupledSampleOptions options;
  options.ode = driver::population_options_for(scene);
  options.seed = scene.seed;
  options.strain.neighbour_factor = scene.coupling.strain_neighbour_factor;
  auto settle_fn = [&](dem::World& w) {
    if (!a.quiet)
      std::cerr << "settling " << w.particles().size() << " particles (dt = " << g(w.dt_s())
                << " s, limited by " << w.time_step().limited_by << ")\n";
    return driver::settle(w, scene.settle, 0.01, [&](double t, double e, double thr) {
      if (!a.quiet && std::fmod(t + 1e-9, 0.1) < 0.01)
        std::cerr << "  settle t = " << g(t, 3) << " s, E_kin = " << g(e, 3) << " J (settled below "
                  << g(thr, 3) << " J)\n";
    });
  };
  auto asm_ = driver::assemble_viscometer(scene, settle_fn, options);
  dem::World& world = *asm_->world;
  if (!a.quiet) {
    std::cout << "scene " << scene.name << " (" << scene.source_name << "): viscometer, series "
              << (scene.series ? std::to_string(*scene.series) : std::string("custom")) << ", "
              << world.particles().size() << " particles, " << world.threads() << " threads\n"
              << "settled in " << g(asm_->settling.t_s, 3) << " s DEM ("
              << g(asm_->settling.wall_s, 3) << " s wall): bed surface "
              << g(asm_->bed_surface_m * 1e3) << " mm, disc at " << g(asm_->geometry.disc_z_m * 1e3)
              << " mm (immersion " << g((asm_->bed_surface_m - asm_->geometry.disc_z_m) * 1e3)
              << " mm)\n";
  }

  driver::ViscometerRun run(scene, *asm_->sample, asm_->rotor_set);
  io::Table rows;
  rows.names = driver::viscometer_row_columns();
  rows.columns.resize(rows.names.size());
  const std::size_t total_levels = run.protocol().size() * scene.rest_min.size();
  std::size_t levels_done = 0;
  const auto loop0 = std::chrono::steady_clock::now();
  while (!run.finished()) {
    const driver::ViscometerRow row = run.next();
    const std::vector<double> v = driver::viscometer_row_values(row);
    for (std::size_t k = 0; k < v.size(); ++k) rows.columns[k].push_back(v[k]);
    if (row.kind == driver::UnitKind::level_end) {
      ++levels_done;
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop0).count();
      const auto& lv = run.progress().test < static_cast<int>(run.progress().tests_done.size())
                           ? run.progress().tests_done.back().levels.back()
                           : run.progress().levels_done.back();
      if (!a.quiet)
        std::cout << "rest " << g(row.rest_min) << " min, " << g(row.rpm, 3) << " rpm "
                  << driver::to_string(row.direction) << ": torque " << g(lv.torque_Nm * 1e6)
                  << " uN m (sd " << g(lv.torque_std_Nm * 1e6, 2) << ")" << (lv.steady ? "" : " not steady")
                  << ", shear rate " << g(lv.shear_rate_dem_per_s, 3) << " 1/s (2w = "
                  << g(lv.shear_rate_analytic_per_s, 3) << "), DEM " << g(lv.dem_window_s, 3)
                  << " s, x_f " << g(row.macro.x_f, 5) << ", bonds " << row.macro.bonds
                  << "  [" << levels_done << "/" << total_levels << ", ETA "
                  << duration_text(el / static_cast<double>(levels_done) *
                                   static_cast<double>(total_levels - levels_done))
                  << "]" << std::endl;
    }
  }
  fs::create_directories(dir);
  io::write_csv(dir / "coupled.csv", rows);
  driver::ViscometerRunInfo info;
  info.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  info.particles = world.particles().size();
  info.settling = asm_->settling;
  info.geometry = asm_->geometry;
  info.bed_surface_m = asm_->bed_surface_m;
  info.dt_s = world.dt_s();
  info.threads = world.threads();
  const auto& tests = run.progress().tests_done;
  io::write_text_atomically(dir / "summary.json",
                            driver::viscometer_summary(scene, tests, info).dump(2) + "\n");
  if (!a.quiet) std::cout << driver::viscometer_torque_table(tests);
  plot_loops(dir / "summary.json", a.quiet);
  if (!a.quiet)
    std::cout << "wrote " << (dir / "summary.json").string() << ", " << (dir / "coupled.csv").string()
              << " in " << duration_text(info.wall_s) << "\n";
  return 0;
}

}  // namespace

void add_run_command(CLI::App& root, int& exit_code) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = root.add_subcommand(
      "run", "a coupled kinetics-DEM run of a lab test (test = \"viscometer\"): docs/COUPLING.md");
  cmd->add_option("scene", args->scene, "coupled scene (TOML; docs/SCENARIO.md)")->required();
  cmd->add_option("-o,--output", args->out_dir, "output directory (default: out/<scene name>)");
  cmd->add_option("--threads", args->threads, "DEM threads (0 = all cores)")->check(CLI::Range(0, 64));
  cmd->add_option("--rest-min", args->rest_min, "test times: accumulated rest in minutes, e.g. 0,5,10");
  cmd->add_option("--restart", args->restart, "continue the run whose output directory is DIR");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress output");
  cmd->callback([args, &exit_code] { exit_code = run_command(*args); });
}

}  // namespace thixodem::app
