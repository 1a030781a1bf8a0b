#include "driver/dem_run_session.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "io/atomic_file.hpp"

namespace thixodem::driver {
namespace {
constexpr std::uint64_t never = std::numeric_limits<std::uint64_t>::max();

// The first multiple of `every` after `step` (never when there is no schedule).
std::uint64_t next_multiple(std::uint64_t step, std::uint64_t every) {
  return every == 0 ? never : (step / every + 1) * every;
}

bool fs_equivalent(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ec;
  const bool same = std::filesystem::equivalent(a.empty() ? "." : a, b.empty() ? "." : b, ec);
  return !ec && same;
}
}  // namespace

DemRunSession::DemRunSession(dem::World& world, io::DemOutput& output, DemSchedule schedule,
                             DemCheckpointPlan checkpoints, DemRunCallbacks callbacks)
    : world_(world), output_(output), schedule_(schedule), ck_(std::move(checkpoints)), cb_(std::move(callbacks)) {
  start_ = world_.step_count();
  rec_every_ = std::max<std::uint64_t>(1, schedule_.record_every);
  snap_every_ = schedule_.snapshot_every;  // 0: first and last only
  if (!ck_.file.empty()) {
    // we hold the output directory's lock: a checkpoint temporary there is a dead run's
    if (fs_equivalent(ck_.file.parent_path(), output_.files().h5.parent_path()))
      io::remove_stale_temporaries(ck_.file);
    io::trial_dem_checkpoint(world_, ck_.meta, output_.position(), ck_.bonds, ck_.clumps, ck_.sections);
  }
  // the first state of a fresh run; a resumed output already holds the rows and snapshots up
  // to its checkpoint, among them those of this step when it is on the schedule
  if (!schedule_.resumed) {
    output_.record(world_);
    output_.snapshot(world_);
  }
  last_rec_ = !schedule_.resumed || start_ % rec_every_ == 0 ? start_ : never;
  last_snap_ = !schedule_.resumed || (snap_every_ > 0 && start_ % snap_every_ == 0) ? start_ : never;
  next_rec_ = next_multiple(start_, rec_every_);
  next_snap_ = next_multiple(start_, snap_every_);
  next_ck_ = ck_.file.empty() ? never : next_multiple(start_, ck_.every_steps);
  last_checkpoint_wall_ = clock::now();
}

DemAdvance DemRunSession::advance_to(std::uint64_t end_step) {
  if (over_) throw std::logic_error("DemRunSession: advance_to after the run ended");
  const bool polling = cb_.progress || ck_.stop_requested;
  try {
    while (world_.step_count() < end_step) {
      const std::uint64_t now = world_.step_count();
      std::uint64_t target = std::min({next_rec_, next_snap_, next_ck_, end_step});
      if (polling) target = std::min(target, now + chunk_limit_);
      const auto t0 = clock::now();
      if (cb_.before_step) {
        while (world_.step_count() < target) {
          cb_.before_step(world_);
          world_.step();
        }
      } else {
        world_.advance(target - now);
      }
      stepping_s_ += std::chrono::duration<double>(clock::now() - t0).count();
      const std::uint64_t done = world_.step_count();
      if (done >= next_rec_) {
        output_.record(world_);
        last_rec_ = done;
        next_rec_ += rec_every_;
      }
      if (done >= next_snap_) {
        output_.snapshot(world_);
        last_snap_ = done;
        next_snap_ += snap_every_;
      }
      if (done >= next_ck_) {
        const double since = std::chrono::duration<double>(clock::now() - last_checkpoint_wall_).count();
        if (since >= ck_.min_wall_s_between) checkpoint();
        next_ck_ += ck_.every_steps;
      }
      if (polling) {  // chunks of ~¼ of the progress interval
        const double rate = static_cast<double>(done - start_) / std::max(stepping_s_, 1e-9);
        chunk_limit_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(0.25 * cb_.progress_interval_s * rate));
      }
      if (ck_.stop_requested && *ck_.stop_requested != 0) {
        serve_stop();
        return DemAdvance::stopped;
      }
      report_progress();
    }
  } catch (const dem::SimulationError& e) {
    DemRunResult& r = result_.run;
    r.faulted = true;
    r.fault_message = e.what();
    r.fault_step = e.step();
    r.fault_particle_id = e.particle_id();
    r.files = output_.finish_faulted(world_, e);  // the last periodic checkpoint is kept
    over_ = true;
    update_totals();
    return DemAdvance::faulted;
  }
  return DemAdvance::reached;
}

void DemRunSession::write_checkpoint(const io::DemOutputPosition& position) {
  if (ck_.file.empty()) return;
  io::write_dem_checkpoint(ck_.file, world_, ck_.meta, position, ck_.bonds, ck_.clumps, ck_.sections);
  last_checkpoint_wall_ = clock::now();
  ++result_.checkpoints_written;
  result_.last_checkpoint_step = world_.step_count();
  result_.has_checkpoint = true;
}

void DemRunSession::checkpoint() {
  if (over_) throw std::logic_error("DemRunSession: checkpoint after the run ended");
  if (ck_.file.empty()) return;
  // the outputs first, so that a checkpoint never points past what is on disk; a kill between
  // the two leaves outputs ahead of the checkpoint, which a restart cuts back
  const io::DemOutputPosition at = output_.position();
  output_.publish(world_);
  write_checkpoint(at);
}

void DemRunSession::stop() {
  if (over_) throw std::logic_error("DemRunSession: stop after the run ended");
  const io::DemOutputPosition at = output_.position();
  output_.publish_interrupted(world_);
  write_checkpoint(at);
  result_.interrupted = true;
  over_ = true;
  update_totals();
}

void DemRunSession::serve_stop() {
  const io::DemOutputPosition at = output_.position();
  output_.publish_interrupted(world_);
  if (result_.last_checkpoint_step != world_.step_count() || !result_.has_checkpoint) write_checkpoint(at);
  result_.interrupted = true;
  over_ = true;
  update_totals();
}

const DemCheckpointRunResult& DemRunSession::finish() {
  if (over_) throw std::logic_error("DemRunSession: finish after the run ended");
  // the last state: a row and a snapshot of their own when off the periodic schedule; the
  // checkpoint's position leaves them out (a continuation does not write them)
  const std::uint64_t done = world_.step_count();
  const io::DemOutputPosition at = output_.position();
  if (last_rec_ != done) output_.record(world_);
  if (last_snap_ != done) output_.snapshot(world_);
  const bool final_checkpoint = result_.last_checkpoint_step != done || !result_.has_checkpoint;
  result_.run.files = output_.finish(world_);
  if (final_checkpoint) write_checkpoint(at);
  over_ = true;
  update_totals();
  return result_;
}

void DemRunSession::update_totals() {
  result_.run.steps_done = world_.step_count() - start_;
  result_.run.wall_s = stepping_s_;
}

void DemRunSession::report_progress() {
  if (!cb_.progress) return;
  const std::uint64_t done = world_.step_count();
  const std::uint64_t end = std::max(schedule_.end_step, done);
  if (!(stepping_s_ - last_report_ >= cb_.progress_interval_s || done == end)) return;
  last_report_ = stepping_s_;
  const double rate = static_cast<double>(done - start_) / std::max(stepping_s_, 1e-9);
  DemRunProgress p;
  p.steps_done = done - start_;
  p.steps_total = end - start_;
  p.t_s = world_.time_s();
  p.t_end_s = world_.time_s() + static_cast<double>(end - done) * world_.dt_s();
  p.wall_s = stepping_s_;
  p.steps_per_s = rate;
  p.eta_s = static_cast<double>(end - done) / std::max(rate, 1e-9);
  cb_.progress(p);
}


}  // namespace thixodem::driver
