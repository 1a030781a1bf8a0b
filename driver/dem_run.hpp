#pragma once
// The time loop of `thixodem dem`: one DemRunSession (driver/dem_run_session.hpp) stepped to
// the end of the run, and the restart that prepares it from a checkpoint.
#include <cstdint>
#include <filesystem>
#include <memory>

#include "driver/dem_run_session.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/dem_output.hpp"

namespace thixodem::driver {

struct DemRunPlan {
  std::uint64_t steps = 0;           // steps to run from the world's current state
  std::uint64_t snapshot_every = 0;  // 0 = first and last only
  std::uint64_t record_every = 1;    // time-series row every this many steps
  bool resumed = false;              // a restart: the output already holds the earlier rows and snapshots
};

// Rows and snapshots on the absolute schedule (multiples of plan.record_every /
// plan.snapshot_every counted from step 0, plus the first state of a fresh run and the last
// state), a checkpoint at every multiple of ck.every_steps and at the end, the outputs
// published at each checkpoint and finished at the end. On a NaN/Inf fault the output is
// finished as "faulted" and the last periodic checkpoint is kept (the faulted state is not
// worth restarting from). When ck.stop_requested becomes non-zero: the outputs published as
// "interrupted", a checkpoint of the current state, then return (interrupted).
DemCheckpointRunResult run_dem_with_checkpoints(dem::World& world, io::DemOutput& output, const DemRunPlan& plan,
                                                const DemCheckpointPlan& ck, const DemRunCallbacks& callbacks = {});

// The same without checkpoints: records the current state (row + snapshot), runs plan.steps
// steps writing rows and snapshots on schedule, records the final state and finishes the
// output (finish_faulted on a NaN/Inf fault: the loop stops at once and reports it in the
// result instead of throwing).
DemRunResult run_dem(dem::World& world, io::DemOutput& output, const DemRunPlan& plan,
                     const DemRunCallbacks& callbacks = {});

// A restart: restores `c` (read from `checkpoint_file`) into `world` (dem::SetupError mapped to
// an InputError naming the file when it does not fit) and opens the run's outputs in `dir`
// cut back to the checkpoint (io::DemOutput's restart constructor; the earlier outputs are
// looked for beside the checkpoint). Bonds and clumps are the caller's to restore after it.
std::unique_ptr<io::DemOutput> resume_dem_run(dem::World& world, const io::DemCheckpoint& c,
                                              const std::filesystem::path& checkpoint_file,
                                              const std::filesystem::path& dir, io::DemOutputInfo info);

}  // namespace thixodem::driver
