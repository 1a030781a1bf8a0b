#include "dem/range_balance.hpp"

#include <algorithm>
#include <cmath>

namespace thixodem::dem {

bool measured_range_shares(std::span<const double> shares, std::span<const double> cost,
                           std::span<const double> time_s, std::span<double> next,
                           double min_move) {
  const std::size_t n = shares.size();
  if (n < 2 || cost.size() != n || time_s.size() != n || next.size() != n) return false;
  auto measured = [&](std::size_t r) {
    return cost[r] > 0.0 && time_s[r] > 0.0 && std::isfinite(cost[r] / time_s[r]);
  };
  double known = 0.0;
  std::size_t n_known = 0;
  for (std::size_t r = 0; r < n; ++r)
    if (measured(r)) {
      known += cost[r] / time_s[r];
      ++n_known;
    }
  if (n_known == 0) return false;
  // a range without an estimate (empty, or not timed) counts as an average one: it is given
  // work back instead of being left out for good
  const double neutral = known / static_cast<double>(n_known);
  const double sum = known + neutral * static_cast<double>(n - n_known);
  const double floor = kMinRangeShareFraction / static_cast<double>(n);
  // recomputed per use instead of stored: no allocation, and `next` may alias `shares`
  // (element r is written only after every read of shares[r])
  auto unnormalised = [&](std::size_t r) {
    const double speed = measured(r) ? cost[r] / time_s[r] : neutral;
    return std::max(floor, 0.5 * shares[r] + 0.5 * speed / sum);
  };
  double total = 0.0;
  for (std::size_t r = 0; r < n; ++r) total += unnormalised(r);
  double moved = 0.0;
  for (std::size_t r = 0; r < n; ++r)
    moved = std::max(moved, std::abs(unnormalised(r) / total - shares[r]));
  if (moved < min_move) return false;
  for (std::size_t r = 0; r < n; ++r) next[r] = unnormalised(r) / total;
  return true;
}

}  // namespace thixodem::dem
