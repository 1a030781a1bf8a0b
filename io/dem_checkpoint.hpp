#pragma once
// Checkpoint and restart of `thixodem dem` (docs/DEM_IO.md "Checkpoint and restart"):
//
//   DIR/checkpoint.h5   written atomically (io/atomic_file.hpp: a temporary name, then rename)
//                       every checkpoint interval of simulated time and at the end of a run.
//     root attributes   thixodem_version, git_hash, scenario (the scene text: io::write_provenance),
//                       format = "thixodem DEM checkpoint", format_version, scene_source,
//                       scene_name, step, time_s, particles, threads, record_every,
//                       snapshot_every, checkpoint_every, end_step
//     /world/           everything dem::World::checkpoint() holds (dem/world_checkpoint.hpp),
//                       bit for bit: particles/ (arrays in the engine's current index order),
//                       pairs/, wall_contacts/, walls/NNN/, pass_begin, the counters and the
//                       time-step information as attributes
//     /run/timeseries/  the time-series rows written so far that an uninterrupted run also
//                       writes (those on the periodic schedule), one dataset per column
//     /run/snapshots/NNNNNN/  the periodic snapshots so far: x, v, ω, class, clump by
//                       persistent id and the wall poses, enough to write them again
//     /bonds, /break_log, /clumps   the bond network and the clumps (io/bonds_clumps_h5.hpp),
//                       when the run has them
//
// A restarted run (`thixodem dem SCENE.toml --restart DIR/checkpoint.h5`) restores the world,
// writes the earlier snapshots and rows into its new DemOutput first, and then continues on the
// same absolute schedule (rows at multiples of record_every, snapshots at multiples of
// snapshot_every, plus the last state), so that its dem.h5 / dem.xdmf / dem_timeseries.csv are
// those of the uninterrupted run. Reading refuses a damaged or foreign file with an
// io::InputError naming the file and what is missing or inconsistent (exit status 2).
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dem/world.hpp"
#include "dem/world_checkpoint.hpp"
#include "io/bonds_clumps_h5.hpp"
#include "io/dem_output.hpp"
#include "io/table.hpp"

namespace thixodem::io {

inline constexpr int dem_checkpoint_format_version = 1;

// What a snapshot showed, by persistent id (row k = particle id k), with the wall poses: enough
// to write the same snapshot again through DemOutput::snapshot.
struct DemSnapshotState {
  double t_s = 0.0;
  std::uint64_t step = 0;
  std::vector<dem::Vec3> x, v, omega;
  std::vector<std::uint8_t> class_id;
  std::vector<std::int32_t> clump;
  std::vector<dem::Vec3> wall_offset;
  std::vector<double> wall_angle;
  std::vector<Eigen::Matrix3d> wall_R;
};
DemSnapshotState capture_snapshot_state(const dem::World& world);

// The outputs of a run so far that a restart must write again: the rows and snapshots on the
// periodic schedule (the uninterrupted run writes exactly those, plus its own last state).
struct DemRunHistory {
  Table rows;  // dem_timeseries_columns
  std::vector<DemSnapshotState> snapshots;
};

struct DemCheckpointMeta {
  std::string scene_text, scene_source, scene_name;
  std::uint64_t record_every = 1, snapshot_every = 1;
  std::uint64_t checkpoint_every = 0;  // 0 = only at the end
  std::uint64_t end_step = 0;          // where the scene's run ends
  // read back only (written from the build): provenance of the file
  std::string version, git_hash;
};

struct DemCheckpoint {
  dem::WorldCheckpoint world;
  DemCheckpointMeta meta;
  DemRunHistory history;
  BondsClumpsCheckpoint extensions;  // empty when the run had no bonds / clumps
};

// Writes world.checkpoint() with `meta` and `history` (and the bond network / clumps when not
// null) to `file`, atomically. Throws std::runtime_error on I/O errors.
void write_dem_checkpoint(const std::filesystem::path& file, const dem::World& world,
                          const DemCheckpointMeta& meta, const DemRunHistory& history,
                          const dem::BondNetwork* bonds = nullptr,
                          const dem::ClumpSystem* clumps = nullptr);

// Reads a checkpoint file; every problem (not HDF5, not a checkpoint, another format version,
// a missing dataset or attribute, wrong sizes or types) is an InputError naming the file and
// the item: "FILE: key 'checkpoint': /world/pairs/xi is missing".
DemCheckpoint read_dem_checkpoint(const std::filesystem::path& file);

// Restores `c` into `world` (dem::SetupError mapped to InputError naming `file` when it does
// not fit: another scene, particle count, walls) and replays the history into `output`: the
// earlier snapshots (the world is set to each snapshot's state in turn and DemOutput::snapshot
// writes it) and the earlier time-series rows. The world ends in the checkpoint's state.
void resume_dem_output(dem::World& world, DemOutput& output, const DemCheckpoint& c,
                       const std::filesystem::path& file);

// ---- the run loop with checkpoints (used by `thixodem dem`) --------------------------------

struct DemCheckpointPlan {
  std::filesystem::path file;   // DIR/checkpoint.h5; empty: no checkpoints, no history (run_dem)
  std::uint64_t every_steps = 0;  // periodic checkpoints at multiples of this step (0 = none)
  // A periodic checkpoint is skipped when less wall time than this has passed since the last
  // one (or the start): the default interval (5 % of the run) of `thixodem dem` uses 60 s, so
  // that short runs write only their final checkpoint; an explicit interval uses 0 (every one).
  double min_wall_s_between = 0.0;
  // When set, polled between chunks of about a quarter of a second of stepping: once it is
  // non-zero (a SIGINT/SIGTERM handler sets it) the run writes a checkpoint of the current
  // state and returns with `interrupted` set, without finishing the output (a restart from
  // that checkpoint writes the complete files).
  const volatile std::sig_atomic_t* stop_requested = nullptr;
  DemCheckpointMeta meta;
  bool resumed = false;           // the output already holds the history (resume_dem_output)
  DemRunHistory history;          // what the run has so far (a restart: the checkpoint's)
  const dem::BondNetwork* bonds = nullptr;   // written into each checkpoint when set
  const dem::ClumpSystem* clumps = nullptr;  // (not owned)
};

struct DemCheckpointRunResult {
  DemRunResult run;
  std::uint64_t checkpoints_written = 0;
  std::uint64_t last_checkpoint_step = 0;  // 0 with checkpoints_written == 0: none
  bool has_checkpoint = false;
  bool interrupted = false;  // stopped by stop_requested; the output was not finished
};

// run_dem (io/dem_output.hpp) with checkpoints: rows and snapshots on the absolute schedule
// (multiples of plan.record_every / plan.snapshot_every counted from step 0, plus the first
// state of a fresh run and the last state), a checkpoint at every multiple of
// ck.every_steps and at the end. On a NaN/Inf fault the output is finished as "faulted" and
// the last periodic checkpoint is kept (the faulted state is not worth restarting from). When
// ck.stop_requested becomes non-zero: a checkpoint of the current state, then return
// (interrupted; `output` unfinished, so its destructor removes the temporary files).
DemCheckpointRunResult run_dem_with_checkpoints(dem::World& world, DemOutput& output,
                                                const DemRunPlan& plan, DemCheckpointPlan& ck,
                                                const DemRunCallbacks& callbacks = {});

}  // namespace thixodem::io
