#pragma once
// The measured balance of the threads' particle ranges (WorldConfig::balance = measured), as a
// plain function of what was measured, so that the rule is testable without a clock: the World
// calls it every balance_interval_steps with each range's share, the pass cost it carried and
// its contact pass's wall-clock time over the interval (dem/world_lists.cpp).
#include <span>

namespace thixodem::dem {

// Each range's speed (cost per second) over the interval sets its share: s_r ∝ cost_r/time_r.
// The new share (written to `next`, same size; `next` may be `shares` itself) is halfway between
// the old one and that estimate, so that timer noise and a core whose speed changes for a
// moment do not make the ranges jump back and forth, and held at kMinRangeShareFraction / n or
// more before the shares are renormalised to sum 1 (so a thread that stalls for a while keeps
// about that share instead of losing its range). A range without an estimate
// (no cost: empty; or no time) counts as one of average speed, so it gets work back. Returns
// false, `next` untouched, when no range has an estimate or when no share would move by
// min_move or more (the World then keeps its partition and ghost lists).
inline constexpr double kMinRangeShareFraction = 0.1;
bool measured_range_shares(std::span<const double> shares, std::span<const double> cost,
                           std::span<const double> time_s, std::span<double> next,
                           double min_move = 0.002);

}  // namespace thixodem::dem
