// World::contact_pass: the hot loop of the engine, once per step. Sets up the pass's view of
// the lists (PassData), runs the range kernel of dem/contact_pass_kernel.hpp on each thread's
// particle range (dem/thread_ranges.hpp: cut at each rebuild and, with the measured balance,
// when the shares move; thread t takes ranges t, t + threads, ...), adds the ghost-tail loads of each range after a barrier, and reduces the per-range
// wall accumulators in range order. The bonded pairs get the registered BondedLaw's policy
// (dem/bonded_law.hpp): one virtual call per step asks it for its kernel; the pass itself
// knows no bond type.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "dem/bonded_law.hpp"
#include "dem/contact_pass_kernel.hpp"
#include "dem/world.hpp"

namespace thixodem::dem {

void World::contact_pass(double dt_increment) {
  PassData d;
  d.x = p_.x.data();
  d.v = p_.v.data();
  d.w = p_.omega.data();
  d.r = p_.radius.data();
  d.m = p_.mass.data();
  d.sqrt_m_eff = pairs_.sqrt_m_eff.data();
  d.pair_offset = pairs_.offset.data();
  d.pair_j = pairs_.j.data();
  d.load_j = threads_ > 1 ? ranges_.load_slots() : pairs_.j.data();
  d.pair_state = pairs_.state.data();
  d.pair_slot = pairs_.law_slot.data();
  d.pair_touch = pairs_.touching.data();
  d.pair_xi = pairs_.xi.data();
  d.pair_roll = pairs_.roll.data();
  d.wall_offset = wall_contacts_.offset.data();
  d.wall_element = wall_contacts_.element.data();
  d.wall_touch = wall_contacts_.touching.data();
  d.wall_xi = wall_contacts_.xi.data();
  d.wall_roll = wall_contacts_.roll.data();
  d.elements = elements_.data();
  d.sets = wall_state_.data();
  d.pp = pp_coeffs_;
  d.dt = dt_increment;
  const int nt = threads_;
  const std::size_t n = p_.size();
  const std::size_t n_sets = wall_defs_.size();
  // The registered bonded law's kernel for this step (its after-rebuild bookkeeping runs here,
  // before the pass); none, or a law with nothing bonded now: the plain kernel. Both are called
  // the same way, out of line, once per range (the plain one inlined here measured no faster).
  const BondedPass bonded = bonded_law_ ? bonded_law_->begin_contact_pass(*this, nt) : BondedPass{};
  static constexpr NoBondedLaw no_law{};
  const RangeKernel kernel = bonded.kernel ? bonded.kernel : &bonded_range_kernel<NoBondedLaw>;
  const void* const policy = bonded.kernel ? bonded.policy : &no_law;
  // the measured balance times each range's pass (ThreadRanges::rebalance)
  const bool timed = nt > 1 && config_.balance == RangeBalance::measured;
  if (timed) ranges_.start_timed_pass();
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
    const int nth = omp_get_num_threads();
    for (int r = t; r < nt; r += nth) {
      ThreadScratch& ts = thread_[static_cast<std::size_t>(r)];
      std::fill(ts.wall_force.begin(), ts.wall_force.end(), Vec3::Zero());
      std::fill(ts.wall_torque.begin(), ts.wall_torque.end(), Vec3::Zero());
      std::fill(ts.wall_power.begin(), ts.wall_power.end(), 0.0);
      std::fill(ts.wall_count.begin(), ts.wall_count.end(), 0U);
      PassAccum acc;
      acc.wall_force = ts.wall_force.data();
      acc.wall_torque = ts.wall_torque.data();
      acc.wall_power = ts.wall_power.data();
      acc.wall_count = ts.wall_count.data();
      const std::size_t need = kBlock * pairs_.max_per_particle;
      if (ts.candidates.size() < need) {
        ts.candidates.resize(need);
        ts.candidate_owner.resize(need);
        ts.geometry.resize(10 * need);
      }
      ContactScratch scratch(ts.geometry.data(), ts.candidates.size());
      acc.scratch = &scratch;
      acc.candidates = ts.candidates.data();
      acc.candidate_owner = ts.candidate_owner.data();
      const auto begin = static_cast<std::size_t>(ranges_.begin(r));
      const auto end = static_cast<std::size_t>(ranges_.end(r));
      Vec3* const F = buffers_.force[static_cast<std::size_t>(r)].data();
      Vec3* const T = buffers_.torque[static_cast<std::size_t>(r)].data();
      // the ghost tail (loads on partners in other ranges, one slot each) starts from zero;
      // cleared here by its writer, so its lines stay in this core's cache
      const std::size_t n_ghosts = ranges_.ghost_count(r);
      std::fill(F + n, F + n + n_ghosts, Vec3::Zero());
      std::fill(T + n, T + n + n_ghosts, Vec3::Zero());
      const double t0 = timed ? omp_get_wtime() : 0.0;
      kernel(d, begin, end, F, T, acc, policy, r);
      if (timed) ranges_.add_pass_time(r, omp_get_wtime() - t0);
    }
    if (nt > 1) {
#pragma omp barrier
      for (int r = t; r < nt; r += nth) ranges_.pull_ghost_loads(r, buffers_, n);
    }
  }
  // fixed-order reduction of the per-buffer results
  for (std::size_t k = 0; k < n_sets; ++k) {
    WallSetState& s = wall_state_[k];
    s.force.setZero();
    s.torque.setZero();
    s.power = 0.0;
    s.contacts = 0;
  }
  for (const ThreadScratch& ts : thread_) {
    for (std::size_t k = 0; k < n_sets; ++k) {
      WallSetState& s = wall_state_[k];
      s.force += ts.wall_force[k];
      s.torque += ts.wall_torque[k];
      s.power += ts.wall_power[k];
      s.contacts += ts.wall_count[k];
    }
  }
}

}  // namespace thixodem::dem
