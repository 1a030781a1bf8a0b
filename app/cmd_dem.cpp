// `thixodem dem SCENE.toml [-o DIR] [--threads N] [--steps S] [-q]`
//
// Reads a DEM scene (docs/DEM_IO.md; io/scene_dem.hpp), builds and initialises the world,
// prints the time step (dt, dt/dt_crit, what limits it), runs it with a progress line on stderr
// (simulated time, steps/s, ETA) for runs longer than a few seconds, writes DIR/dem.h5,
// DIR/dem.xdmf and DIR/dem_timeseries.csv (io/dem_output.hpp) and prints a summary (final
// energies, contacts, maximum overlap, wall forces and torques).
//
// Exit status: 0 done; 2 bad input (scene problem, including the engine's set-up refusals:
// initial overlaps, particles outside their walls, dt above critical) before anything is
// written; 1 a NaN/Inf fault during the run (diagnostic printed; the files are written with
// status = "faulted" and the last good snapshot) or an internal error.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "app/commands.hpp"
#include "dem/world.hpp"
#include "io/dem_output.hpp"
#include "io/input_error.hpp"
#include "io/scene_dem.hpp"

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;

std::string g(double x, int digits = 4) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, x);
  return b;
}

std::string duration_text(double s) {
  if (!std::isfinite(s)) return "?";
  char b[48];
  if (s < 60.0)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 3600.0)
    std::snprintf(b, sizeof b, "%d min %02d s", static_cast<int>(s / 60.0), static_cast<int>(std::fmod(s, 60.0)));
  else
    std::snprintf(b, sizeof b, "%d h %02d min", static_cast<int>(s / 3600.0),
                  static_cast<int>(std::fmod(s, 3600.0) / 60.0));
  return b;
}

struct DemArgs {
  std::string scene;
  std::string out_dir;
  std::optional<int> threads;
  std::optional<long long> steps;
  bool quiet = false;
};

int run_dem_command(const DemArgs& a) {
  const io::DemScene scene = io::read_dem_scene(a.scene);
  if (a.threads && (*a.threads < 0 || *a.threads > 64))
    throw io::InputError("--threads", std::nullopt, "threads", "expected 0 (all cores) to 64");
  const auto world = io::build_dem_world(scene, a.threads);  // SetupError -> InputError (exit 2)
  const dem::TimeStepInfo& ts = world->time_step();
  const std::uint64_t steps = a.steps ? static_cast<std::uint64_t>(*a.steps)
                                      : io::steps_for(scene, ts.dt_s);
  io::DemRunPlan plan;
  plan.steps = steps;
  plan.snapshot_every = io::snapshot_every_steps(scene, ts.dt_s);
  plan.record_every = io::timeseries_every_steps(scene, ts.dt_s);
  const fs::path dir = a.out_dir.empty() ? fs::path("out") / fs::path(a.scene).stem() : fs::path(a.out_dir);

  if (!a.quiet) {
    std::printf("scene %s (%s): %zu particles, %zu wall sets, %d threads\n", scene.name.c_str(),
                scene.source_name.c_str(), world->particles().size(), world->wall_set_count(),
                world->threads());
    std::printf("dt = %s s (%s), dt_crit = %s s, dt/dt_crit = %s; limited by the %s\n",
                g(ts.dt_s).c_str(), ts.automatic ? "automatic" : "given", g(ts.dt_crit_s).c_str(),
                g(ts.ratio, 3).c_str(), ts.limited_by.c_str());
    std::printf("run: %llu steps = %s s; snapshot every %llu steps, time-series row every %llu steps\n",
                static_cast<unsigned long long>(steps), g(static_cast<double>(steps) * ts.dt_s).c_str(),
                static_cast<unsigned long long>(plan.snapshot_every),
                static_cast<unsigned long long>(plan.record_every));
    std::fflush(stdout);
  }

  io::DemOutputInfo info;
  info.scene_text = scene.text;
  info.scene_source = scene.source_name;
  info.scene_name = scene.name;
  io::DemOutput output(dir, *world, info);

  // Progress on stderr once the run has taken a few seconds: "\r" on a terminal, one line
  // every 10 s otherwise (logs).
  io::DemRunCallbacks cb;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  bool printed = false;
  double last_line = 0.0;
  if (!a.quiet) {
    cb.progress_interval_s = 1.0;
    cb.progress = [&](const io::DemRunProgress& p) {
      if (p.wall_s < 3.0 && p.steps_done < p.steps_total) return;
      if (!printed && p.steps_done == p.steps_total) return;  // short run: no progress line
      if (!tty && p.wall_s - last_line < 10.0 && p.steps_done < p.steps_total) return;
      last_line = p.wall_s;
      std::fprintf(stderr, "%st = %s / %s s (%5.1f %%), %s steps/s, ETA %s%s", tty ? "\r" : "",
                   g(p.t_s).c_str(), g(p.t_end_s).c_str(),
                   100.0 * static_cast<double>(p.steps_done) / static_cast<double>(std::max<std::uint64_t>(1, p.steps_total)),
                   g(p.steps_per_s, 3).c_str(), duration_text(p.eta_s).c_str(), tty ? "   " : "\n");
      std::fflush(stderr);
      printed = true;
    };
  }
  const io::DemRunResult r = io::run_dem(*world, output, plan, cb);
  if (printed && tty) std::fprintf(stderr, "\n");

  if (r.faulted) {
    std::fprintf(stderr, "thixodem: the run stopped at step %llu: %s\n",
                 static_cast<unsigned long long>(r.fault_step), r.fault_message.c_str());
    std::fprintf(stderr,
                 "thixodem: %s written with status \"faulted\"; last good snapshot at step %llu\n",
                 r.files.h5.string().c_str(),
                 static_cast<unsigned long long>(output.last_snapshot_step()));
    return 1;
  }
  if (a.quiet) return 0;
  const dem::EnergyReport e = world->energies();
  const dem::ContactStats st = world->contact_stats();
  const double pps = static_cast<double>(r.steps_done) * static_cast<double>(world->particles().size()) /
                     std::max(r.wall_s, 1e-9);
  std::printf("done: t = %s s, %llu steps in %s s of stepping (%s steps/s, %s particle-steps/s), "
              "%llu list rebuilds\n",
              g(world->time_s()).c_str(), static_cast<unsigned long long>(r.steps_done),
              g(r.wall_s, 3).c_str(), g(static_cast<double>(r.steps_done) / std::max(r.wall_s, 1e-9), 3).c_str(),
              g(pps, 3).c_str(), static_cast<unsigned long long>(world->rebuild_count()));
  std::printf("energies [J]: kinetic %s (rotational %s), gravitational %s, elastic %s, total %s; "
              "work done by walls %s\n",
              g(e.kinetic_translational).c_str(), g(e.kinetic_rotational).c_str(),
              g(e.gravitational).c_str(), g(e.elastic).c_str(), g(e.total()).c_str(),
              g(world->wall_work()).c_str());
  std::printf("contacts: %llu particle-particle, %llu particle-wall; max overlap %s of the radius\n",
              static_cast<unsigned long long>(st.particle_particle),
              static_cast<unsigned long long>(st.particle_wall), g(st.max_overlap_ratio, 3).c_str());
  for (std::size_t k = 0; k < world->wall_set_count(); ++k) {
    const dem::WallSetState& s = world->wall_state(k);
    std::printf("wall %-10s F = (%s, %s, %s) N, T = (%s, %s, %s) N m, T_axis = %s N m, %u contacts\n",
                world->wall_set(k).name.c_str(), g(s.force.x()).c_str(), g(s.force.y()).c_str(),
                g(s.force.z()).c_str(), g(s.torque.x()).c_str(), g(s.torque.y()).c_str(),
                g(s.torque.z()).c_str(), g(s.torque.dot(s.axis)).c_str(), s.contacts);
  }
  std::printf("wrote %s, %s, %s (%zu snapshots)\n", r.files.h5.string().c_str(),
              r.files.xdmf.string().c_str(), r.files.csv.string().c_str(), output.snapshot_count());
  return 0;
}

}  // namespace

void add_dem_command(CLI::App& root, int& exit_code) {
  auto args = std::make_shared<DemArgs>();
  CLI::App* cmd = root.add_subcommand(
      "dem", "run a DEM scene (TOML, docs/DEM_IO.md): writes DIR/dem.h5, DIR/dem.xdmf, "
             "DIR/dem_timeseries.csv");
  cmd->add_option("scene", args->scene, "scene file (TOML; units in the key names)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output-dir", args->out_dir,
                  "output directory (created); default out/<scene file stem>");
  cmd->add_option("--threads", args->threads,
                  "OpenMP threads for the engine (0 = all cores); overrides the scene's `threads`")
      ->check(CLI::Range(0, 64));
  cmd->add_option("--steps", args->steps,
                  "run this many time steps instead of the scene's steps / duration_s")
      ->check(CLI::Range(1LL, 1000000000000LL));
  cmd->add_flag("-q,--quiet", args->quiet, "write the files, print nothing (errors still go to stderr)");
  cmd->callback([args, &exit_code] { exit_code = run_dem_command(*args); });
}

}  // namespace thixodem::app
