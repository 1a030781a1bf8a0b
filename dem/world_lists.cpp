// Rebuilding the contact lists: escape check, binning, the periodic renumbering in Morton order
// of the cells (cache locality: particles that are neighbours in space become neighbours in
// memory, so the gathers of the contact pass hit cache lines already loaded), the new lists with
// their history carried over, and the load-balanced ranges of the contact pass.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <numeric>
#include <utility>
#include <vector>

#include "dem/range_balance.hpp"
#include "dem/range_chunks.hpp"
#include "dem/thread_local_buffer.hpp"
#include "dem/world.hpp"
#include "dem/message_format.hpp"

namespace thixodem::dem {
namespace {
// Interleaves the low 21 bits of x, y, z (Morton / Z-order code).
std::uint64_t spread3(std::uint32_t v) {
  std::uint64_t x = v & 0x1FFFFFU;
  x = (x | x << 32) & 0x1F00000000FFFFULL;
  x = (x | x << 16) & 0x1F0000FF0000FFULL;
  x = (x | x << 8) & 0x100F00F00F00F00FULL;
  x = (x | x << 4) & 0x10C30C30C30C30C3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}
std::uint64_t morton3(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return spread3(x) | spread3(y) << 1 | spread3(z) << 2;
}

std::string g(double x) { return format_number(x); }

// The cut of `ranges` ranges over n particles taken in some order (cost(k): the pass cost of
// the k-th): begin[r] = the position where the cumulative cost reaches the shares of the
// ranges before r (begin[0] = 0, begin[ranges] = n). partition_ranges cuts the index order;
// group_range_edges cuts a renumbering's order the same way, to know where the cut will fall.
template <class Cost>
void cut_by_shares(std::size_t n, std::size_t ranges, const std::vector<double>& shares, double total,
                   Cost cost, std::vector<std::uint32_t>& begin) {
  begin.assign(ranges + 1, static_cast<std::uint32_t>(n));
  begin[0] = 0;
  double acc = 0.0, cut = total * shares[0];
  std::size_t t = 0;
  for (std::size_t k = 0; k < n; ++k) {
    while (t + 1 < ranges && acc >= cut) {
      begin[++t] = static_cast<std::uint32_t>(k);
      cut += total * shares[t];
    }
    acc += cost(k);
  }
}
}  // namespace

void World::rebuild_lists(bool allow_reorder) {
  const std::size_t n = p_.size();
  const auto ni = static_cast<std::int64_t>(n);
  std::atomic<bool> any_escaped{false};
  for_each_range(pass_begin_, n, threads_, [&](std::size_t b, std::size_t e) {
    bool out = false;
    for (std::size_t i = b; i < e; ++i) {
      const Vec3& x = p_.x[i];
      out = out || (x.array() < grid_.lo.array()).any() || (x.array() > grid_.hi.array()).any();
    }
    if (out) any_escaped.store(true, std::memory_order_relaxed);
  });
  const bool escaped = any_escaped.load(std::memory_order_relaxed);
  for (std::size_t i = 0; escaped && i < n; ++i) {
    const Vec3& x = p_.x[i];
    if ((x.array() < grid_.lo.array()).any() || (x.array() > grid_.hi.array()).any()) {
      // NaN positions fail every comparison and are caught by the finite check instead
      throw SimulationError("particle " + std::to_string(p_.id[i]) + " left the domain box at step " +
                                std::to_string(step_) + " (t = " + g(t_) + " s): x = (" + g(x.x()) +
                                ", " + g(x.y()) + ", " + g(x.z()) + ") m; box (" + g(grid_.lo.x()) +
                                ", " + g(grid_.lo.y()) + ", " + g(grid_.lo.z()) + ") .. (" +
                                g(grid_.hi.x()) + ", " + g(grid_.hi.y()) + ", " + g(grid_.hi.z()) +
                                ") m — an unstable step or a missing wall",
                            step_, p_.id[i], describe_particle(i));
    }
  }
  grid_.bin(p_.x, pass_begin_, threads_);
  std::vector<std::uint32_t> old_index;
  const bool first = rebuilds_ == 0;
  // with several ranges the second rebuild renumbers too: the first has no lists yet to find
  // the ranges' edges by (group_range_edges)
  const bool regroup = threads_ > 1 && rebuilds_ == 1;
  if (allow_reorder &&
      (first || regroup || step_ - last_reorder_step_ >= config_.reorder_interval_steps)) {
    // Morton (Z-order) of the cells: neighbours in all three directions stay close in memory
    // (cell order with x fastest puts the particles of the next z layer a whole layer away:
    // 2× slower per particle-step from 1e5 particles on, where the arrays leave the cache)
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
    const auto nx = static_cast<std::uint32_t>(grid_.nx), ny = static_cast<std::uint32_t>(grid_.ny);
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t k = 0; k < ni; ++k) {
      const std::uint32_t c = grid_.cell_of[static_cast<std::size_t>(k)];
      keyed[static_cast<std::size_t>(k)] = {morton3(c % nx, (c / nx) % ny, c / (nx * ny)),
                                            static_cast<std::uint32_t>(k)};
    }
    std::sort(keyed.begin(), keyed.end());
    if (threads_ > 1 && !first) group_range_edges(keyed);
    bool identity = true;
    for (std::size_t k = 0; k < n && identity; ++k) identity = keyed[k].second == k;
    last_reorder_step_ = step_;
    if (!identity) {
      old_index.resize(n);
      for (std::size_t k = 0; k < n; ++k) old_index[k] = keyed[k].second;
      p_.permute(old_index);
      for (std::size_t i = 0; i < n; ++i) index_of_id_[p_.id[i]] = static_cast<std::uint32_t>(i);
      for (StepExtension* e : extensions_) e->on_reorder(old_index);
      grid_.bin(p_.x, pass_begin_, threads_);
      ++reorders_;
    }
  }
  std::swap(pairs_, pairs_old_);
  std::swap(wall_contacts_, wall_contacts_old_);
  lost_.clear();
  build_pair_list(p_, grid_, skin_, pairs_old_, old_index, pairs_, threads_, pass_begin_, scratch_,
                  lost_);
  build_wall_list(p_, elements_, wall_state_, skin_, wall_contacts_old_, old_index, wall_contacts_,
                  threads_, pass_begin_, scratch_);
  x_at_build_.resize(n);
  for_each_range(pass_begin_, n, threads_, [&](std::size_t b, std::size_t e) {
    std::copy(p_.x.begin() + static_cast<std::ptrdiff_t>(b), p_.x.begin() + static_cast<std::ptrdiff_t>(e),
              x_at_build_.begin() + static_cast<std::ptrdiff_t>(b));
  });
  for (auto& s : wall_state_) {
    s.offset_at_build = s.offset;
    s.angle_at_build = s.angle;
  }
  partition_ranges();
  derive_classes();  // bonded entries renumbered, or dropped with their pair (lost_pairs())
  rebuild_requested_ = false;
  ++rebuilds_;
}

// The particle ranges of the sweeps: contiguous, cut where the cumulative pass cost (1 per
// particle + 1 per pair entry + 2 per wall entry: the contact pass's work) reaches each
// range's share of the total (equal shares, or those rebalance_ranges measured).
void World::partition_ranges() {
  cut_by_shares(p_.size(), static_cast<std::size_t>(threads_), range_share_, total_pass_cost(),
                [&](std::size_t i) { return pass_cost(i); }, pass_begin_);
  sum_range_costs();
  build_ghost_lists();
}

void World::sum_range_costs() {
  range_cost_.assign(static_cast<std::size_t>(threads_), 0.0);
  for (int r = 0; r < threads_; ++r)
    for (auto i = static_cast<std::size_t>(range_begin(r)); i < static_cast<std::size_t>(range_begin(r + 1)); ++i)
      range_cost_[static_cast<std::size_t>(r)] += pass_cost(i);
}

// Measured balance (WorldConfig::balance): the shares from each range's measured speed over
// the last interval (dem/range_balance.hpp); true when they changed.
bool World::rebalance_ranges() {
  const bool changed =
      measured_range_shares(range_share_, balance_cost_, balance_time_, range_share_,
                            config_.balance_min_move);
  std::fill(balance_time_.begin(), balance_time_.end(), 0.0);
  std::fill(balance_cost_.begin(), balance_cost_.end(), 0.0);
  balance_steps_ = 0;
  if (changed) ++rebalances_;
  return changed;
}

void World::build_ghost_lists() {
  const auto n = static_cast<std::uint32_t>(p_.size());
  ghost_.resize(static_cast<std::size_t>(threads_));
  if (threads_ == 1) {  // one range: no partner outside it
    ghost_[0].clear();
    load_j_.clear();
    buffers_.force[0].resize(p_.size(), Vec3::Zero());
    buffers_.torque[0].resize(p_.size(), Vec3::Zero());
    return;
  }
  load_j_.resize(pairs_.entries());
#pragma omp parallel for num_threads(threads_) schedule(static, 1)
  for (int b = 0; b < threads_; ++b) {
    ThreadLocalBuffer<std::uint32_t> local(ghost_[static_cast<std::size_t>(b)]);
    std::vector<std::uint32_t>& gl = local.get();
    ThreadScratch& ts = thread_[static_cast<std::size_t>(b)];
    ThreadLocalBuffer<std::uint32_t> local_cross(ts.cross_entries);
    std::vector<std::uint32_t>& cross = local_cross.get();
    std::vector<std::uint32_t>& slot = ts.ghost_slot;  // kNoSlot except while this runs
    slot.resize(n, kNoSlot);
    const auto lo = static_cast<std::uint32_t>(range_begin(b));
    const auto hi = static_cast<std::uint32_t>(range_begin(b + 1));
    // one sweep over the range's entries: own partners keep their index, the others are
    // collected (each once) and their entries remembered
    for (std::uint32_t e = pairs_.offset[lo]; e < pairs_.offset[hi]; ++e) {
      const std::uint32_t j = pairs_.j[e];
      load_j_[e] = j;
      if (j >= lo && j < hi) continue;
      cross.push_back(e);
      if (slot[j] == kNoSlot) {
        slot[j] = 0;
        gl.push_back(j);
      }
    }
    std::sort(gl.begin(), gl.end());  // slots in index order: the owner's pull reads them in order
    for (std::size_t k = 0; k < gl.size(); ++k) slot[gl[k]] = static_cast<std::uint32_t>(k);
    for (const std::uint32_t e : cross) load_j_[e] = n + slot[pairs_.j[e]];
    for (const std::uint32_t j : gl) slot[j] = kNoSlot;
  }
  // each buffer: the particles, then its range's ghost tail (cleared by the pass that fills it)
  for (int b = 0; b < threads_; ++b) {
    const std::size_t size = p_.size() + ghost_[static_cast<std::size_t>(b)].size();
    buffers_.force[static_cast<std::size_t>(b)].resize(size, Vec3::Zero());
    buffers_.torque[static_cast<std::size_t>(b)].resize(size, Vec3::Zero());
  }
}

// Range r adds the loads the other ranges' passes wrote for its particles (their ghost tails,
// read front to back) to its own buffer, in range order (deterministic). Called after every
// range's pass has finished.
void World::pull_ghost_loads(int r) {
  const auto lo = static_cast<std::uint32_t>(range_begin(r));
  const auto hi = static_cast<std::uint32_t>(range_begin(r + 1));
  const std::size_t n = p_.size();
  Vec3* const F = buffers_.force[static_cast<std::size_t>(r)].data();
  Vec3* const T = buffers_.torque[static_cast<std::size_t>(r)].data();
  for (int b = 0; b < threads_; ++b) {
    if (b == r) continue;
    const auto& gl = ghost_[static_cast<std::size_t>(b)];
    const Vec3* const Fb = buffers_.force[static_cast<std::size_t>(b)].data() + n;
    const Vec3* const Tb = buffers_.torque[static_cast<std::size_t>(b)].data() + n;
    auto s = static_cast<std::size_t>(std::lower_bound(gl.begin(), gl.end(), lo) - gl.begin());
    for (; s < gl.size() && gl[s] < hi; ++s) {
      F[gl[s]] += Fb[s];
      T[gl[s]] += Tb[s];
    }
  }
}

// Within the ranges the new Morton order will be cut into (the current shares of the current
// lists' pass cost, as partition_ranges will cut), the particles with a listed partner in a
// lower range first and those with one in a higher range last, each group in Morton order. A
// range's pass reads the state of its ghosts (its partners in other ranges) every step, just
// after their owner's core wrote it; in plain Morton order they are spread through the
// neighbour range, about one per cache line, and each line crosses between the cores (≈ 250 ns
// here). Grouped at the range's edge they fill whole lines: 2.7 per line of a Vec3 array.
// Two threads, benchmark scene: the two ranges' passes took 11 % more than one thread's pass
// in plain Morton order, 7 % grouped (docs/DEM.md §8). A deterministic function of the state
// and the shares (the cost balance stays a pure function of the input).
void World::group_range_edges(std::vector<std::pair<std::uint64_t, std::uint32_t>>& keyed) const {
  const std::size_t n = keyed.size();
  const auto nt = static_cast<std::size_t>(threads_);
  if (pairs_.offset.size() != n + 1 || range_share_.size() != nt) return;
  std::vector<std::uint32_t> begin, range_of(n);
  cut_by_shares(n, nt, range_share_, total_pass_cost(),
                [&](std::size_t k) { return pass_cost(keyed[k].second); }, begin);
  for (std::size_t r = 0; r < nt; ++r)
    for (std::size_t k = begin[r]; k < begin[r + 1]; ++k)
      range_of[keyed[k].second] = static_cast<std::uint32_t>(r);
  std::vector<std::uint8_t> group(n, 1);  // 0: next to a lower range, 1: inside, 2: next to a higher
  auto mark = [&](std::uint32_t a, std::uint32_t b) {
    if (range_of[b] < range_of[a]) group[a] = 0;
    else if (group[a] == 1) group[a] = 2;
  };
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t e = pairs_.offset[i]; e < pairs_.offset[i + 1]; ++e) {
      const std::uint32_t j = pairs_.j[e];
      if (range_of[i] == range_of[j]) continue;
      mark(i, j);
      mark(j, i);
    }
  std::stable_sort(keyed.begin(), keyed.end(), [&](const auto& a, const auto& b) {
    const std::uint32_t ra = range_of[a.second], rb = range_of[b.second];
    return ra != rb ? ra < rb : group[a.second] < group[b.second];
  });
}

}  // namespace thixodem::dem
