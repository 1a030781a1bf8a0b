#pragma once
// The machinery of a DEM run that a time loop drives chunk by chunk (docs/DEM_IO.md "The run
// loop"): time-series rows and snapshots on the absolute schedule, periodic checkpoints (each
// one first publishes the outputs, then writes DIR/checkpoint.h5 with where they stood), stop
// requests (a SIGINT/SIGTERM handler's flag), progress with an ETA, and the NaN/Inf fault path.
//
// `thixodem dem` drives it with one advance_to(end) (driver/dem_run.hpp). A coupled loop
// (settle → test → rest → test …) drives the same session macro step by macro step:
//
//   DemRunSession s(world, output, schedule, checkpoints, callbacks);
//   for (each macro step) {
//     if (s.advance_to(macro_end_step) != DemAdvance::reached) break;   // stopped or faulted
//     ... kinetics advance, topology changes (between steps) ...
//     output.record(coupling_series, row);       // its own time series (DemOutputInfo::extra_series)
//     s.checkpoint();                             // optional: a checkpoint between macro steps
//   }
//   s.stopped() ? ... : s.finish();
//
// and keeps its own state in the same checkpoint through DemCheckpointPlan::sections.
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "dem/errors.hpp"
#include "dem/world.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/dem_output.hpp"

namespace thixodem::driver {

// When rows and snapshots are written, counted from step 0 (an absolute schedule: a restarted
// run writes the rows of the uninterrupted one).
struct DemSchedule {
  std::uint64_t record_every = 1;    // a time-series row at every multiple of this step
  std::uint64_t snapshot_every = 0;  // a snapshot at every multiple (0: the first and last state only)
  std::uint64_t end_step = 0;        // where the whole run ends (progress and ETA; 0: unknown)
  bool resumed = false;              // the output already holds the rows and snapshots up to now
};

struct DemCheckpointPlan {
  std::filesystem::path file;     // DIR/checkpoint.h5; empty: no checkpoints
  std::uint64_t every_steps = 0;  // periodic checkpoints at multiples of this step (0 = none)
  // A periodic checkpoint is skipped when less wall time than this has passed since the last
  // one (or the start): the default interval (5 % of the run) of `thixodem dem` uses 60 s, so
  // that short runs write only their final checkpoint; an explicit interval uses 0 (every one).
  double min_wall_s_between = 0.0;
  // When set, polled between chunks of about a quarter of a second of stepping: once it is
  // non-zero (a SIGINT/SIGTERM handler sets it) advance_to publishes the outputs (status
  // "interrupted"), writes a checkpoint of the current state and returns DemAdvance::stopped.
  const volatile std::sig_atomic_t* stop_requested = nullptr;
  io::DemCheckpointMeta meta;
  const dem::BondNetwork* bonds = nullptr;   // written into each checkpoint when set
  const dem::ClumpSystem* clumps = nullptr;  // (not owned)
  std::vector<io::CheckpointSection> sections;  // a coupled loop's own state
};

struct DemRunProgress {
  std::uint64_t steps_done = 0, steps_total = 0;
  double t_s = 0.0, t_end_s = 0.0;
  double wall_s = 0.0;  // of stepping since the start of the run
  double steps_per_s = 0.0;
  double eta_s = 0.0;
};

struct DemRunCallbacks {
  // Called about every `progress_interval_s` of stepping time, and at the end (never when null).
  std::function<void(const DemRunProgress&)> progress;
  double progress_interval_s = 1.0;
  // Called before every step when set (tests inject a NaN through World::particles()); the
  // loop then steps one step at a time.
  std::function<void(dem::World&)> before_step;
};

struct DemRunResult {
  bool faulted = false;
  std::string fault_message;  // SimulationError::what()
  std::uint64_t fault_step = 0;
  std::uint32_t fault_particle_id = 0;
  std::uint64_t steps_done = 0;
  double wall_s = 0.0;  // of stepping only (output excluded)
  io::DemOutputFiles files;
};

struct DemCheckpointRunResult {
  DemRunResult run;
  std::uint64_t checkpoints_written = 0;
  std::uint64_t last_checkpoint_step = 0;  // 0 with checkpoints_written == 0: none
  bool has_checkpoint = false;
  bool interrupted = false;  // stopped by stop_requested
};

enum class DemAdvance { reached, stopped, faulted };

class DemRunSession {
 public:
  // A fresh run (schedule.resumed false) records its first state (a row and a snapshot) at
  // once. With checkpoints, the checkpoint writer is tried in memory first (a refusal now,
  // not at the first checkpoint) and the temporaries a killed run left are removed.
  DemRunSession(dem::World& world, io::DemOutput& output, DemSchedule schedule, DemCheckpointPlan checkpoints,
                DemRunCallbacks callbacks = {});

  // Steps the world up to the absolute step `end_step`, writing rows, snapshots and
  // checkpoints on schedule. `stopped`: a stop request was served (outputs published as
  // "interrupted", a checkpoint of the state reached written); `faulted`: a NaN/Inf fault
  // (outputs published as "faulted", the last periodic checkpoint kept). No further stepping
  // after either.
  DemAdvance advance_to(std::uint64_t end_step);
  // Publishes the outputs and writes a checkpoint of the current state now (between macro
  // steps of a coupled loop); nothing when no checkpoint file is planned.
  void checkpoint();
  // A loop's own stop between its units (a coupled loop that polls its stop request itself,
  // leaving DemCheckpointPlan::stop_requested unset so that no stop falls inside a unit): the
  // outputs published as "interrupted" and a checkpoint of the current state written — always,
  // even at the step of the last one, since the loop's own state may have moved without a DEM
  // step — then the session is over.
  void stop();
  // The end of the run: the last state as a row and a snapshot (when off the schedule), the
  // outputs published as "complete", a final checkpoint (unless one is of this very step).
  const DemCheckpointRunResult& finish();

  const DemCheckpointRunResult& result() const { return result_; }
  bool stopped() const { return result_.interrupted; }
  bool faulted() const { return result_.run.faulted; }
  io::DemOutput& output() { return output_; }

 private:
  using clock = std::chrono::steady_clock;
  void write_checkpoint(const io::DemOutputPosition& position);
  void serve_stop();
  void report_progress();
  void update_totals();

  dem::World& world_;
  io::DemOutput& output_;
  DemSchedule schedule_;
  DemCheckpointPlan ck_;
  DemRunCallbacks cb_;
  DemCheckpointRunResult result_;
  std::uint64_t start_ = 0, rec_every_ = 1, snap_every_ = 1;
  std::uint64_t last_rec_ = 0, last_snap_ = 0, next_rec_ = 0, next_snap_ = 0, next_ck_ = 0;
  std::uint64_t chunk_limit_ = 16;
  double stepping_s_ = 0.0, last_report_ = 0.0;
  clock::time_point last_checkpoint_wall_;
  bool over_ = false;  // finished, stopped or faulted
};

}  // namespace thixodem::driver
