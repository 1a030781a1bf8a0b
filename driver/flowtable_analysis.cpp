#include "driver/flowtable_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace thixodem::driver {
namespace {

// Union–find over particle indices (path halving, union by size).
struct Groups {
  std::vector<std::size_t> parent, size;
  explicit Groups(std::size_t n) : parent(n), size(n, 1) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size[a] < size[b]) std::swap(a, b);
    parent[b] = a;
    size[a] += size[b];
  }
};

}  // namespace

SpreadMeasurement measure_spread(const std::vector<dem::Vec3>& x, const std::vector<double>& r,
                                 double gap_m, std::vector<std::uint8_t>* in_deposit) {
  if (x.size() != r.size()) throw std::invalid_argument("measure_spread: positions and radii differ in count");
  SpreadMeasurement m;
  const std::size_t n = x.size();
  if (in_deposit) in_deposit->clear();
  if (n == 0) return m;
  const double r_max = *std::max_element(r.begin(), r.end());
  // a square grid of the plane with cells as wide as the longest link (2 r_max + gap): linked
  // discs lie in the same or adjacent cells
  const double cell = 2.0 * r_max + gap_m;
  double lo_x = x[0].x(), lo_y = x[0].y();
  for (const dem::Vec3& p : x) {
    lo_x = std::min(lo_x, p.x());
    lo_y = std::min(lo_y, p.y());
  }
  std::vector<std::pair<std::int64_t, std::size_t>> keyed(n);
  auto cx = [&](std::size_t i) { return static_cast<std::int64_t>(std::floor((x[i].x() - lo_x) / cell)); };
  auto cy = [&](std::size_t i) { return static_cast<std::int64_t>(std::floor((x[i].y() - lo_y) / cell)); };
  constexpr std::int64_t stride = 1 << 20;
  for (std::size_t i = 0; i < n; ++i) keyed[i] = {cx(i) * stride + cy(i), i};
  std::sort(keyed.begin(), keyed.end());
  Groups groups(n);
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = keyed[a].second;
    const std::int64_t ix = cx(i), iy = cy(i);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const std::int64_t key = (ix + dx) * stride + (iy + dy);
        auto it = std::lower_bound(keyed.begin(), keyed.end(), std::make_pair(key, std::size_t{0}));
        for (; it != keyed.end() && it->first == key; ++it) {
          const std::size_t j = it->second;
          if (j <= i) continue;
          const double d = std::hypot(x[i].x() - x[j].x(), x[i].y() - x[j].y());
          if (d - r[i] - r[j] <= gap_m) groups.join(i, j);
        }
      }
  }
  // the group with the largest solid volume (Σ r³); ties: the one of the lowest index
  std::vector<double> volume(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) volume[groups.find(i)] += r[i] * r[i] * r[i];
  std::size_t best = groups.find(0);
  for (std::size_t i = 0; i < n; ++i)
    if (volume[i] > volume[best]) best = i;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  if (in_deposit) in_deposit->assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (in_deposit) (*in_deposit)[i] = groups.find(i) == best ? 1 : 0;
    if (groups.find(i) != best) {
      ++m.strays;
      continue;
    }
    ++m.deposit_particles;
    x_lo = std::min(x_lo, x[i].x() - r[i]);
    x_hi = std::max(x_hi, x[i].x() + r[i]);
    y_lo = std::min(y_lo, x[i].y() - r[i]);
    y_hi = std::max(y_hi, x[i].y() + r[i]);
    m.height_m = std::max(m.height_m, x[i].z() + r[i]);
  }
  m.diameters_m = {x_hi - x_lo, y_hi - y_lo};
  m.diameter_m = 0.5 * (m.diameters_m[0] + m.diameters_m[1]);
  m.centre_m = {0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi)};
  return m;
}

double SpreadStillness::update(double t_s, const std::array<double, 2>& diameters_mm, double tol_mm) {
  const bool moved = since_s < 0.0 || std::abs(diameters_mm[0] - reference_mm[0]) > tol_mm ||
                     std::abs(diameters_mm[1] - reference_mm[1]) > tol_mm;
  if (moved) {
    since_s = t_s;
    reference_mm = diameters_mm;
  }
  return t_s - since_s;
}

}  // namespace thixodem::driver
