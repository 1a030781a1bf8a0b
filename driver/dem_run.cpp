#include "driver/dem_run.hpp"

#include "io/input_error.hpp"

namespace thixodem::driver {

DemCheckpointRunResult run_dem_with_checkpoints(dem::World& world, io::DemOutput& output, const DemRunPlan& plan,
                                                const DemCheckpointPlan& ck, const DemRunCallbacks& callbacks) {
  const std::uint64_t end = world.step_count() + plan.steps;
  DemSchedule schedule;
  schedule.record_every = plan.record_every;
  schedule.snapshot_every = plan.snapshot_every;
  schedule.end_step = end;
  schedule.resumed = plan.resumed;
  DemRunSession session(world, output, schedule, ck, callbacks);
  if (session.advance_to(end) == DemAdvance::reached) return session.finish();
  return session.result();
}

DemRunResult run_dem(dem::World& world, io::DemOutput& output, const DemRunPlan& plan,
                     const DemRunCallbacks& callbacks) {
  return run_dem_with_checkpoints(world, output, plan, DemCheckpointPlan{}, callbacks).run;
}

std::unique_ptr<io::DemOutput> resume_dem_run(dem::World& world, const io::DemCheckpoint& c,
                                              const std::filesystem::path& checkpoint_file,
                                              const std::filesystem::path& dir, io::DemOutputInfo info) {
  try {
    world.restore(c.world);
  } catch (const dem::SetupError& e) {
    throw io::InputError(checkpoint_file.string(), std::nullopt, "checkpoint", e.what());
  }
  const std::filesystem::path source = checkpoint_file.has_parent_path() ? checkpoint_file.parent_path() : ".";
  return std::make_unique<io::DemOutput>(dir, world, std::move(info), c.output, source);
}

}  // namespace thixodem::driver
