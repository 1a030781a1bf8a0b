// ThreadRanges (dem/thread_ranges.hpp): the cut of the particles into the threads' ranges, the
// measured balance's bookkeeping, the ghost lists and the pull of the ghost loads.
#include "dem/thread_ranges.hpp"

#include <omp.h>

#include <algorithm>
#include <stdexcept>

#include "dem/range_balance.hpp"
#include "dem/thread_local_buffer.hpp"

namespace thixodem::dem {

RangeBalance parse_range_balance(const std::string& text) {
  if (text == "cost") return RangeBalance::cost;
  if (text == "measured") return RangeBalance::measured;
  throw std::invalid_argument("thread balance: expected cost or measured, got '" + text + "'");
}

const char* to_string(RangeBalance balance) {
  return balance == RangeBalance::measured ? "measured" : "cost";
}

namespace {

// The contact pass's work for particle i: 1 + its pair entries + 2 per wall entry.
double pass_cost(const PairList& pairs, const WallContactList& walls, std::size_t i) {
  return 1.0 + (pairs.offset[i + 1] - pairs.offset[i]) + 2.0 * (walls.offset[i + 1] - walls.offset[i]);
}
double total_pass_cost(const PairList& pairs, const WallContactList& walls) {
  return static_cast<double>(pairs.offset.size() - 1) + static_cast<double>(pairs.entries()) +
         2.0 * static_cast<double>(walls.entries());
}

// The cut of `ranges` ranges over n particles taken in some order (cost(k): the pass cost of
// the k-th): begin[r] = the position where the cumulative cost reaches the shares of the
// ranges before r (begin[0] = 0, begin[ranges] = n). partition cuts the index order;
// group_edges cuts a renumbering's order the same way, to know where the cut will fall.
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

void ThreadRanges::reset(int threads) {
  const auto nt = static_cast<std::size_t>(std::max(1, threads));
  begin_.clear();
  share_.assign(nt, 1.0 / static_cast<double>(nt));
  cost_.assign(nt, 0.0);
  measured_cost_.assign(nt, 0.0);
  time_.assign(nt, 0.0);
  steps_ = 0;
  rebalances_ = 0;
  ghost_.assign(nt, {});
  load_j_.clear();
  scratch_.assign(nt, Scratch{});
}

void ThreadRanges::partition(const PairList& pairs, const WallContactList& walls, ForceBuffers& buffers) {
  const std::size_t n = pairs.offset.size() - 1;
  cut_by_shares(n, share_.size(), share_, total_pass_cost(pairs, walls),
                [&](std::size_t i) { return pass_cost(pairs, walls, i); }, begin_);
  sum_costs(pairs, walls);
  build_ghosts(pairs, n, buffers);
}

void ThreadRanges::restore(std::span<const std::uint32_t> bounds, RangeBalance balance,
                           const PairList& pairs, const WallContactList& walls, ForceBuffers& buffers) {
  const std::size_t nt = share_.size(), n = pairs.offset.size() - 1;
  std::fill(share_.begin(), share_.end(), 1.0 / static_cast<double>(nt));
  std::fill(measured_cost_.begin(), measured_cost_.end(), 0.0);  // nothing measured on these yet
  std::fill(time_.begin(), time_.end(), 0.0);
  steps_ = 0;
  if (bounds.size() != nt + 1 || bounds.front() != 0 || bounds.back() != n) {
    partition(pairs, walls, buffers);  // another thread count: equal shares over the lists
    return;
  }
  begin_.assign(bounds.begin(), bounds.end());
  sum_costs(pairs, walls);
  const double total = total_pass_cost(pairs, walls);
  if (balance == RangeBalance::measured && total > 0.0)
    for (std::size_t r = 0; r < nt; ++r) share_[r] = cost_[r] / total;
  build_ghosts(pairs, n, buffers);
}

void ThreadRanges::sum_costs(const PairList& pairs, const WallContactList& walls) {
  cost_.assign(share_.size(), 0.0);
  for (int r = 0; r < count(); ++r)
    for (auto i = static_cast<std::size_t>(begin(r)); i < static_cast<std::size_t>(end(r)); ++i)
      cost_[static_cast<std::size_t>(r)] += pass_cost(pairs, walls, i);
}

void ThreadRanges::start_timed_pass() {
  for (std::size_t r = 0; r < cost_.size(); ++r) measured_cost_[r] += cost_[r];
}

bool ThreadRanges::rebalance(double min_move) {
  const bool changed = measured_range_shares(share_, measured_cost_, time_, share_, min_move);
  std::fill(time_.begin(), time_.end(), 0.0);
  std::fill(measured_cost_.begin(), measured_cost_.end(), 0.0);
  steps_ = 0;
  if (changed) ++rebalances_;
  return changed;
}

void ThreadRanges::build_ghosts(const PairList& pairs, std::size_t particles, ForceBuffers& buffers) {
  const auto n = static_cast<std::uint32_t>(particles);
  const int nt = count();
  if (nt == 1) {  // one range: no partner outside it
    ghost_[0].clear();
    load_j_.clear();
    buffers.force[0].resize(particles, Vec3::Zero());
    buffers.torque[0].resize(particles, Vec3::Zero());
    return;
  }
  load_j_.resize(pairs.entries());
#pragma omp parallel for num_threads(nt) schedule(static, 1)
  for (int b = 0; b < nt; ++b) {
    ThreadLocalBuffer<std::uint32_t> local(ghost_[static_cast<std::size_t>(b)]);
    std::vector<std::uint32_t>& gl = local.get();
    Scratch& ts = scratch_[static_cast<std::size_t>(b)];
    ThreadLocalBuffer<std::uint32_t> local_cross(ts.cross_entries);
    std::vector<std::uint32_t>& cross = local_cross.get();
    std::vector<std::uint32_t>& slot = ts.ghost_slot;  // kNoSlot except while this runs
    slot.resize(n, kNoSlot);
    const auto lo = static_cast<std::uint32_t>(begin(b));
    const auto hi = static_cast<std::uint32_t>(end(b));
    // one sweep over the range's entries: own partners keep their index, the others are
    // collected (each once) and their entries remembered
    for (std::uint32_t e = pairs.offset[lo]; e < pairs.offset[hi]; ++e) {
      const std::uint32_t j = pairs.j[e];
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
    for (const std::uint32_t e : cross) load_j_[e] = n + slot[pairs.j[e]];
    for (const std::uint32_t j : gl) slot[j] = kNoSlot;
  }
  // each buffer: the particles, then its range's ghost tail (cleared by the pass that fills it)
  for (int b = 0; b < nt; ++b) {
    const std::size_t size = particles + ghost_[static_cast<std::size_t>(b)].size();
    buffers.force[static_cast<std::size_t>(b)].resize(size, Vec3::Zero());
    buffers.torque[static_cast<std::size_t>(b)].resize(size, Vec3::Zero());
  }
}

void ThreadRanges::pull_ghost_loads(int r, ForceBuffers& buffers, std::size_t particles) const {
  const auto lo = static_cast<std::uint32_t>(begin(r));
  const auto hi = static_cast<std::uint32_t>(end(r));
  Vec3* const F = buffers.force[static_cast<std::size_t>(r)].data();
  Vec3* const T = buffers.torque[static_cast<std::size_t>(r)].data();
  for (int b = 0; b < count(); ++b) {
    if (b == r) continue;
    const auto& gl = ghost_[static_cast<std::size_t>(b)];
    const Vec3* const Fb = buffers.force[static_cast<std::size_t>(b)].data() + particles;
    const Vec3* const Tb = buffers.torque[static_cast<std::size_t>(b)].data() + particles;
    auto s = static_cast<std::size_t>(std::lower_bound(gl.begin(), gl.end(), lo) - gl.begin());
    for (; s < gl.size() && gl[s] < hi; ++s) {
      F[gl[s]] += Fb[s];
      T[gl[s]] += Tb[s];
    }
  }
}

// A range's pass reads the state of its ghosts (its partners in other ranges) every step, just
// after their owner's core wrote it; in plain Morton order they are spread through the
// neighbour range, about one per cache line, and each line crosses between the cores. Grouped
// at the range's edge they fill whole lines (bench/RESULTS.md, "Figures behind the code's
// design": edge grouping).
void ThreadRanges::group_edges(std::vector<std::pair<std::uint64_t, std::uint32_t>>& keyed,
                               const PairList& pairs, const WallContactList& walls) const {
  const std::size_t n = keyed.size();
  const std::size_t nt = share_.size();
  if (pairs.offset.size() != n + 1 || walls.offset.size() != n + 1) return;
  std::vector<std::uint32_t> begin, range_of(n);
  cut_by_shares(n, nt, share_, total_pass_cost(pairs, walls),
                [&](std::size_t k) { return pass_cost(pairs, walls, keyed[k].second); }, begin);
  for (std::size_t r = 0; r < nt; ++r)
    for (std::size_t k = begin[r]; k < begin[r + 1]; ++k)
      range_of[keyed[k].second] = static_cast<std::uint32_t>(r);
  std::vector<std::uint8_t> group(n, 1);  // 0: next to a lower range, 1: inside, 2: next to a higher
  auto mark = [&](std::uint32_t a, std::uint32_t b) {
    if (range_of[b] < range_of[a]) group[a] = 0;
    else if (group[a] == 1) group[a] = 2;
  };
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t e = pairs.offset[i]; e < pairs.offset[i + 1]; ++e) {
      const std::uint32_t j = pairs.j[e];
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
