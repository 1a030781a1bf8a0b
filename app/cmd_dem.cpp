// `thixodem dem SCENE.toml [-o DIR] [--threads N] [--pin-threads M] [--balance measured|cost]
//                [--steps S] [--checkpoint-interval-s T]
//                [--restart DIR/checkpoint.h5] [-q]`
//
// Reads a DEM scene (docs/DEM_IO.md; io/scene_dem.hpp), builds and initialises the world,
// prints the time step (dt, dt/dt_crit, what limits it), runs it with a progress line on stderr
// (simulated time, steps/s, ETA) for runs longer than a few seconds, writes DIR/dem.h5,
// DIR/dem.xdmf and DIR/dem_timeseries.csv (io/dem_output.hpp) and prints a summary (final
// energies, contacts, maximum overlap, wall forces and torques). The outputs are appended as
// the run goes and published at every checkpoint; DIR/checkpoint.h5 holds the state to continue
// every checkpoint interval and at the end (io/dem_checkpoint.hpp); --restart continues from
// one to the scene's end, cutting the outputs back to the checkpoint first, so that they end as
// those of the uninterrupted run (bit-identical for the same thread count with one thread or
// --balance cost / thread_balance = "cost"). The time loop is driver/dem_run.hpp's.
//
// Exit status: 0 done; 2 bad input (scene problem, including the engine's set-up refusals:
// initial overlaps, particles outside their walls, dt above critical) before anything is
// written, or an unusable checkpoint (damaged, another scene), or DIR in use by another run;
// 130 / 143 interrupted by SIGINT / SIGTERM (the outputs so far are published with status
// "interrupted" and a checkpoint of the state reached is written: --restart completes them);
// 1 a NaN/Inf fault during the run (diagnostic printed; the files are written with status =
// "faulted" and the last good snapshot) or an internal error.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "app/commands.hpp"
#include "app/text_format.hpp"
#include "app/stop_signals.hpp"
#include "app/thread_options.hpp"
#include "dem/thread_affinity.hpp"
#include "dem/world.hpp"
#include "dem/world_checkpoint.hpp"
#include "driver/dem_run.hpp"
#include "io/atomic_file.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/dem_output.hpp"
#include "io/input_error.hpp"
#include "io/scene_dem.hpp"

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;

struct DemArgs {
  std::string scene;
  std::optional<std::string> out_dir;
  std::optional<int> threads;
  std::optional<double> steps;  // a double: "--steps 1e3" is a whole number too
  std::optional<double> checkpoint_interval_s;
  std::string restart;
  std::string pin_threads = "auto";
  std::optional<std::string> balance;
  bool quiet = false;
};

// 1-based number of the first line where the two texts differ (0 = equal).
long first_differing_line(const std::string& a, const std::string& b) {
  if (a == b) return 0;
  long line = 1;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (a[i] != b[i]) return line;
    if (a[i] == '\n') ++line;
  }
  return line;
}

int run_dem_command(const DemArgs& a) {
  const StopOnSignals signals;  // from the start: a signal during the set-up stops at step one
  io::DemScene scene = io::read_dem_scene(a.scene);
  if (a.balance) scene.config.balance = dem::parse_range_balance(*a.balance);
  if (a.threads && (*a.threads < 0 || *a.threads > 64))
    throw io::InputError("--threads", std::nullopt, "threads", "expected 0 (all cores) to 64");
  if (a.checkpoint_interval_s && !(*a.checkpoint_interval_s >= 0.0 && std::isfinite(*a.checkpoint_interval_s)))
    throw io::InputError("command line", std::nullopt, "--checkpoint-interval-s",
                         "expected a finite simulated time >= 0 (s; 0 = only at the end), got " +
                             g(*a.checkpoint_interval_s));
  if (a.steps && !(*a.steps >= 1.0 && *a.steps <= io::dem_domain::max_steps && std::floor(*a.steps) == *a.steps))
    throw io::InputError("command line", std::nullopt, "--steps",
                         "expected a whole number of time steps in [1, 1e12], got " + g(*a.steps, 17));
  if (a.out_dir && a.out_dir->empty())
    throw io::InputError("command line", std::nullopt, "--output-dir",
                         "expected a directory name, got an empty string; leave -o out to write to "
                         "out/<scene file stem> (or the checkpoint's directory with --restart)");
  const auto world = io::build_dem_world(scene, a.threads);  // SetupError -> InputError (exit 2)
  const dem::PinningReport pinning =
      dem::pin_openmp_threads(world->threads(), dem::parse_thread_pinning(a.pin_threads));

  // a restart: the checkpoint must be readable and belong to this scene and world before
  // anything is written (InputError -> exit 2)
  std::optional<io::DemCheckpoint> restart;
  if (!a.restart.empty()) {
    restart = io::read_dem_checkpoint(a.restart);
    if (const long line = first_differing_line(restart->meta.scene_text, scene.text); line > 0)
      throw io::InputError(a.restart, std::nullopt, "checkpoint",
                           "it was written for another scene text (" + restart->meta.scene_source +
                               ", first difference at line " + std::to_string(line) + " of " +
                               scene.source_name + "): restart with the scene the run was started with");
    if (const std::string why = dem::checkpoint_mismatch(*world, restart->world); !why.empty())
      throw io::InputError(a.restart, std::nullopt, "checkpoint", "it does not fit the scene's world: " + why);
  }
  const dem::TimeStepInfo ts = restart ? restart->world.time_step : world->time_step();
  const std::uint64_t start = restart ? restart->world.step : 0;
  const std::uint64_t scene_steps = io::steps_for(scene, ts.dt_s);
  const std::uint64_t steps = a.steps ? static_cast<std::uint64_t>(*a.steps)
                                      : (scene_steps > start ? scene_steps - start : 0);
  driver::DemRunPlan plan;
  plan.steps = steps;
  plan.snapshot_every = io::snapshot_every_steps(scene, ts.dt_s);
  plan.record_every = io::timeseries_every_steps(scene, ts.dt_s);
  plan.resumed = restart.has_value();
  const fs::path dir = a.out_dir           ? fs::path(*a.out_dir)
                       : restart           ? fs::path(a.restart).parent_path()
                                           : fs::path("out") / fs::path(a.scene).stem();
  driver::DemCheckpointPlan ckp;
  ckp.file = dir / "checkpoint.h5";
  ckp.every_steps = io::checkpoint_every_steps(scene, ts.dt_s, a.checkpoint_interval_s);
  const bool default_interval = !a.checkpoint_interval_s && !scene.checkpoint_interval_s;
  ckp.min_wall_s_between = default_interval ? 60.0 : 0.0;  // default: for runs of minutes
  ckp.stop_requested = &stop_signal;
  ckp.meta.scene_text = scene.text;
  ckp.meta.scene_source = scene.source_name;
  ckp.meta.scene_name = scene.name;
  ckp.meta.record_every = plan.record_every;
  ckp.meta.snapshot_every = plan.snapshot_every;
  ckp.meta.checkpoint_every = ckp.every_steps;
  ckp.meta.end_step = scene_steps;
  // what the run will write, within the domain before the first step (InputError at the key)
  io::check_dem_output_domain(scene, ts.dt_s, start + steps, ckp.every_steps);

  if (!a.quiet) {
    std::printf("scene %s (%s): %zu particles, %zu wall sets, %d threads\n", scene.name.c_str(),
                scene.source_name.c_str(), world->particles().size(), world->wall_set_count(),
                world->threads());
    std::printf("%s\n", pinning.detail.c_str());
    if (world->threads() > 1)
      std::printf("thread balance: %s\n",
                  scene.config.balance == dem::RangeBalance::measured
                      ? "measured (ranges follow each thread's measured speed; repeats agree to rounding)"
                      : "cost (repeats bit-identical)");
    std::printf("dt = %s s (%s), dt_crit = %s s, dt/dt_crit = %s; limited by the %s\n",
                g(ts.dt_s).c_str(), ts.automatic ? "automatic" : "given", g(ts.dt_crit_s).c_str(),
                g(ts.ratio, 3).c_str(), ts.limited_by.c_str());
    if (restart)
      std::printf("restart from %s: step %llu (t = %s s), written by thixodem %s (%s) on %d threads%s\n",
                  a.restart.c_str(), static_cast<unsigned long long>(start), g(restart->world.t_s).c_str(),
                  restart->meta.version.c_str(), restart->meta.git_hash.c_str(), restart->world.threads,
                  restart->world.threads == world->threads()
                      ? ""
                      : " (another thread count: the continuation equals the uninterrupted run to "
                        "rounding, not bit for bit)");
    std::printf("run: %llu steps = %s s; snapshot every %llu steps, time-series row every %llu steps\n",
                static_cast<unsigned long long>(steps), g(static_cast<double>(steps) * ts.dt_s).c_str(),
                static_cast<unsigned long long>(plan.snapshot_every),
                static_cast<unsigned long long>(plan.record_every));
    if (ckp.every_steps > 0)
      std::printf("checkpoint %s every %llu steps (%s s%s) and at the end\n", ckp.file.string().c_str(),
                  static_cast<unsigned long long>(ckp.every_steps),
                  g(static_cast<double>(ckp.every_steps) * ts.dt_s).c_str(),
                  default_interval ? ", 5 % of the run, at most one a minute" : "");
    else
      std::printf("checkpoint %s at the end\n", ckp.file.string().c_str());
    std::fflush(stdout);
  }

  io::DemOutputInfo info;
  info.scene_text = scene.text;
  info.scene_source = scene.source_name;
  info.scene_name = scene.name;
  // the outputs: a fresh run's, or the restarted run's cut back to its checkpoint (the world
  // restored first); DIR locked against a second run writing it (exit 2)
  std::unique_ptr<io::DemOutput> output;
  try {
    if (restart) {
      output = driver::resume_dem_run(*world, *restart, a.restart, dir, info);
      restart.reset();
    } else {
      output = std::make_unique<io::DemOutput>(dir, *world, info);
    }
  } catch (const io::DirectoryBusy& e) {
    throw io::InputError(dir.string(), std::nullopt, "output-dir", e.what());
  }

  // Progress on stderr once the run has taken a few seconds: "\r" on a terminal, one line
  // every 10 s otherwise (logs).
  driver::DemRunCallbacks cb;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  bool printed = false;
  double last_line = 0.0;
  if (!a.quiet) {
    cb.progress_interval_s = 1.0;
    cb.progress = [&](const driver::DemRunProgress& p) {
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
  const driver::DemCheckpointRunResult cr = driver::run_dem_with_checkpoints(*world, *output, plan, ckp, cb);
  const driver::DemRunResult& r = cr.run;
  if (printed && tty) std::fprintf(stderr, "\n");

  if (cr.interrupted) {
    std::fprintf(stderr,
                 "thixodem: interrupted (signal %d) at step %llu (t = %s s): the outputs so far and the "
                 "checkpoint %s written; continue with: thixodem dem %s --restart %s --threads %d "
                 "(the same thread count continues bit for bit)\n",
                 static_cast<int>(stop_signal), static_cast<unsigned long long>(world->step_count()),
                 g(world->time_s()).c_str(), ckp.file.string().c_str(), a.scene.c_str(),
                 ckp.file.string().c_str(), world->threads());
    return 128 + static_cast<int>(stop_signal);
  }
  if (r.faulted) {
    std::fprintf(stderr, "thixodem: the run stopped at step %llu: %s\n",
                 static_cast<unsigned long long>(r.fault_step), r.fault_message.c_str());
    std::fprintf(stderr,
                 "thixodem: %s written with status \"faulted\"; last good snapshot at step %llu\n",
                 r.files.h5.string().c_str(),
                 static_cast<unsigned long long>(output->last_snapshot_step()));
    if (cr.has_checkpoint)
      std::fprintf(stderr, "thixodem: last checkpoint %s at step %llu (restart with --restart)\n",
                   ckp.file.string().c_str(), static_cast<unsigned long long>(cr.last_checkpoint_step));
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
              r.files.xdmf.string().c_str(), r.files.csv.string().c_str(), output->snapshot_count());
  std::printf("checkpoint %s at step %llu (%llu written by this run)\n", ckp.file.string().c_str(),
              static_cast<unsigned long long>(cr.last_checkpoint_step),
              static_cast<unsigned long long>(cr.checkpoints_written));
  return 0;
}

}  // namespace

void add_dem_command(CLI::App& root, int& exit_code) {
  auto args = std::make_shared<DemArgs>();
  CLI::App* cmd = root.add_subcommand(
      "dem", "run a DEM scene (TOML, docs/DEM_IO.md): writes DIR/dem.h5, DIR/dem.xdmf, "
             "DIR/dem_timeseries.csv, and DIR/checkpoint.h5 (restart with --restart)");
  cmd->add_option("scene", args->scene, "scene file (TOML; units in the key names)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output-dir", args->out_dir,
                  "output directory (created); default out/<scene file stem>");
  cmd->add_option("--threads", args->threads,
                  "OpenMP threads for the engine (0 = all cores); overrides the scene's `threads`")
      ->check(CLI::Range(0, 64));
  add_pin_threads_option(*cmd, args->pin_threads);
  add_balance_option(*cmd, args->balance,
                     "overrides the scene's `thread_balance` (default cost)");
  cmd->add_option("--steps", args->steps,
                  "run this many time steps instead of the scene's steps / duration_s (with "
                  "--restart: this many more steps)")
      ->check(CLI::Number);  // whole and in [1, 1e12]: checked with a message of its own
  cmd->add_option("--checkpoint-interval-s", args->checkpoint_interval_s,
                  "simulated time in s between checkpoints DIR/checkpoint.h5 (overrides the scene's "
                  "[output] checkpoint_interval_s; default every 5 % of the run but at most one a minute of wall time; 0 = only at the end)");
  cmd->add_option("--restart", args->restart,
                  "continue from this checkpoint (DIR/checkpoint.h5 of a run of the same scene) to the "
                  "scene's end; the outputs are cut back to the checkpoint and continued, so that they end as "
                  "those of the uninterrupted run (default DIR: the checkpoint's directory)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("-q,--quiet", args->quiet, "write the files, print nothing (errors still go to stderr)");
  cmd->callback([args, &exit_code] { exit_code = run_dem_command(*args); });
}

}  // namespace thixodem::app
