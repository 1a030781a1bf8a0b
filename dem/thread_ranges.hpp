#pragma once
// The threads' particle ranges: contiguous ranges of the particle index, one per thread, used by
// EVERY sweep of a step (drift, contact pass, reduction + kick, and the list build's chunks,
// dem/range_chunks.hpp), so that a particle's state and loads stay in the cache of the core that
// computes its contacts. ThreadRanges cuts them, balances them and keeps what the contact pass
// needs to write loads across their boundaries (the ghost lists).
//
// * The cut: range r starts where the cumulative pass cost (1 per particle + 1 per pair entry +
//   2 per wall entry: the contact pass's work) reaches the shares of the ranges before it
//   (partition, at each list rebuild).
// * The shares (RangeBalance): `cost` — equal shares of the cost model, always; a run is then a
//   pure function of its input for a given thread count (repeats bit for bit, and a restart too:
//   the checkpoint stores the ranges). `measured` — each range's contact pass is timed and every
//   balance_interval_steps its share moves halfway to its measured speed
//   (measured_range_shares, dem/range_balance.hpp), for cores that are not equally fast; the
//   summation order then depends on the timings, so repeats agree only to rounding. One thread:
//   one range, nothing to balance. The cost balance is the default (WorldConfig::balance).
// * The ghosts: ghost list b holds the particles outside range b whose loads range b's pass
//   writes (partners of its particles across the boundary), sorted; ghost s of range b has load
//   slot N + s in force buffer b (the buffer's tail past the particles), and load_slots() gives
//   each pair-list entry its partner's slot (the partner's index, or N + s across the
//   boundary). After the pass each range adds the tail slots of its particles from the other
//   buffers into its own entries (pull_ghost_loads), in range order: no line of a range's
//   particle entries is written by another core, and the reduction reads one buffer per
//   particle.
// * The renumbering (World's list rebuild, dem/world_lists.cpp) groups each range's edge
//   particles at its ends (group_edges): another range's pass reads those particles' state
//   every step, and grouped they fill whole cache lines instead of sharing them.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dem/pair_list.hpp"
#include "dem/step_extension.hpp"

namespace thixodem::dem {

enum class RangeBalance { cost, measured };
// "cost" / "measured"; anything else is a std::invalid_argument naming the choices
RangeBalance parse_range_balance(const std::string& text);
const char* to_string(RangeBalance balance);

class ThreadRanges {
 public:
  // `threads` ranges with equal shares, nothing measured, not cut yet (bounds() empty).
  void reset(int threads);

  int count() const { return static_cast<int>(share_.size()); }
  // b_0 = 0 <= … <= b_count = N: range r is [bounds()[r], bounds()[r + 1])
  std::span<const std::uint32_t> bounds() const { return begin_; }
  std::int64_t begin(int r) const { return begin_[static_cast<std::size_t>(r)]; }
  std::int64_t end(int r) const { return begin_[static_cast<std::size_t>(r) + 1]; }
  // each range's share of the pass cost (equal, or as the measured balance set them)
  const std::vector<double>& shares() const { return share_; }
  std::uint64_t rebalances() const { return rebalances_; }

  // Cuts the particles of the lists at the shares, then the ghost lists and load slots; sizes
  // each force buffer to its particles and its ghost tail.
  void partition(const PairList& pairs, const WallContactList& walls, ForceBuffers& buffers);
  // After a restore: the saved bounds when they fit (same count of ranges: the same summation
  // order as the run that saved them; a measured balance goes on from the shares they
  // represent, a cost balance keeps equal shares for later cuts), else a new cut at equal
  // shares. The measurement starts anew either way.
  void restore(std::span<const std::uint32_t> bounds, RangeBalance balance, const PairList& pairs,
               const WallContactList& walls, ForceBuffers& buffers);
  // The renumbering's order `keyed` (Morton key, old index) regrouped: within the ranges the
  // current shares of the current lists will cut it into, the particles with a listed partner
  // in a lower range first, those with one in a higher range last, each group in its order. A
  // deterministic function of the state and the shares.
  void group_edges(std::vector<std::pair<std::uint64_t, std::uint32_t>>& keyed, const PairList& pairs,
                   const WallContactList& walls) const;

  // ---- the measured balance ----
  // Before a timed pass: each range's cost counts for this step.
  void start_timed_pass();
  void add_pass_time(int r, double seconds) { time_[static_cast<std::size_t>(r)] += seconds; }
  // Counts a step; true every `interval` steps (then the caller asks rebalance()).
  bool interval_done(std::uint64_t interval) { return ++steps_ >= interval; }
  // New shares from the measured speeds (measured_range_shares); true when they moved by
  // min_move or more (the caller then cuts again). The measurement starts anew.
  bool rebalance(double min_move);

  // ---- the contact pass's ghost loads ----
  // Each list entry's partner load slot (its index, or N + ghost slot); empty with one range.
  const std::uint32_t* load_slots() const { return load_j_.data(); }
  std::size_t ghost_count(int r) const { return ghost_[static_cast<std::size_t>(r)].size(); }
  // Range r adds the loads the other ranges' passes wrote for its particles (their ghost tails,
  // front to back, in range order) to its own buffer. After every range's pass.
  void pull_ghost_loads(int r, ForceBuffers& buffers, std::size_t particles) const;

 private:
  void sum_costs(const PairList& pairs, const WallContactList& walls);
  void build_ghosts(const PairList& pairs, std::size_t particles, ForceBuffers& buffers);

  std::vector<std::uint32_t> begin_;  // the bounds
  std::vector<double> share_;         // fraction of the total pass cost given to each range
  std::vector<double> cost_;          // pass cost of each range as cut
  std::vector<double> measured_cost_;  // Σ over the steps since the last rebalance: range cost
  std::vector<double> time_;           // and its contact pass's wall-clock time, s
  std::uint64_t steps_ = 0, rebalances_ = 0;
  std::vector<std::vector<std::uint32_t>> ghost_;
  std::vector<std::uint32_t> load_j_;
  struct alignas(64) Scratch {
    std::vector<std::uint32_t> ghost_slot;     // slot of each ghost while building, else kNoSlot
    std::vector<std::uint32_t> cross_entries;  // entries with a ghost partner
  };
  std::vector<Scratch> scratch_;
  static constexpr std::uint32_t kNoSlot = 0xFFFFFFFFU;
};

}  // namespace thixodem::dem
