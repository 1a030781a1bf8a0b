#pragma once
// The measured balance of the threads' particle ranges (WorldConfig::balance = measured), as a
// plain function of what was measured, so that the rule is testable without a clock: the World
// calls it every balance_interval_steps with each range's share, the pass cost it carried and
// its contact pass's wall-clock time over the interval (dem/world_lists.cpp).
#include <span>

namespace thixodem::dem {

// Each range's speed (cost per second) over the interval sets its share: s_r ∝ cost_r/time_r.
// The new share (written to `next`, same size) is halfway between the old one and that
// estimate (`next` may be `shares` itself), so that timer noise and a core whose speed changes for a moment do not make the
// ranges jump back and forth. Returns false, `next` untouched, when a range has no cost or no
// time (nothing to estimate from) or when no share would move by min_move or more (the World
// then keeps its partition and ghost lists).
bool measured_range_shares(std::span<const double> shares, std::span<const double> cost,
                           std::span<const double> time_s, std::span<double> next,
                           double min_move = 0.002);

}  // namespace thixodem::dem
