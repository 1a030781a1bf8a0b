#include "dem/range_balance.hpp"

#include <algorithm>
#include <cmath>

namespace thixodem::dem {

bool measured_range_shares(std::span<const double> shares, std::span<const double> cost,
                           std::span<const double> time_s, std::span<double> next,
                           double min_move) {
  const std::size_t n = shares.size();
  if (n < 2 || cost.size() != n || time_s.size() != n || next.size() != n) return false;
  double sum = 0.0;
  for (std::size_t r = 0; r < n; ++r) {
    if (!(cost[r] > 0.0) || !(time_s[r] > 0.0) || !std::isfinite(cost[r] / time_s[r])) return false;
    sum += cost[r] / time_s[r];
  }
  double moved = 0.0;
  for (std::size_t r = 0; r < n; ++r)
    moved = std::max(moved, std::abs(0.5 * (cost[r] / time_s[r] / sum - shares[r])));
  if (moved < min_move) return false;
  for (std::size_t r = 0; r < n; ++r) next[r] = 0.5 * shares[r] + 0.5 * (cost[r] / time_s[r] / sum);
  return true;
}

}  // namespace thixodem::dem
