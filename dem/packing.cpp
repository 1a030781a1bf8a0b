#include "dem/packing.hpp"
#include "dem/message_format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "dem/errors.hpp"
#include "dem/rng.hpp"

namespace thixodem::dem {
namespace {
std::string g(double x) { return format_number(x, 4); }
}  // namespace

double region_volume(const PackingRegion& r) {
  if (r.shape == PackingRegion::Shape::box) return (r.box_max - r.box_min).prod();
  return std::numbers::pi * (r.rho_max * r.rho_max - r.rho_min * r.rho_min) * (r.z_max - r.z_min);
}

std::vector<PackedSphere> random_loose_packing(const PackingSpec& spec) {
  if (!(spec.r_min > 0.0 && spec.r_max >= spec.r_min))
    throw SetupError("packing: radii must satisfy 0 < r_min <= r_max");
  if (!(spec.clearance >= 0.0)) throw SetupError("packing: clearance must be >= 0");
  const PackingRegion& reg = spec.region;
  Vec3 lo, hi;  // bounding box of the region
  if (reg.shape == PackingRegion::Shape::box) {
    lo = reg.box_min;
    hi = reg.box_max;
    if (!((hi - lo).minCoeff() > 2.0 * spec.r_max))
      throw SetupError("packing: the box is thinner than the largest particle diameter");
  } else {
    if (!(reg.rho_min >= 0.0 && reg.rho_max - reg.rho_min > 2.0 * spec.r_max &&
          reg.z_max - reg.z_min > 2.0 * spec.r_max))
      throw SetupError("packing: the annulus is thinner than the largest particle diameter");
    lo = reg.axis_origin + Vec3(-reg.rho_max, -reg.rho_max, reg.z_min);
    hi = reg.axis_origin + Vec3(reg.rho_max, reg.rho_max, reg.z_max);
  }
  Rng rng(spec.seed);
  std::vector<PackedSphere> out;
  out.reserve(spec.count);
  std::vector<double> radii(spec.count);
  for (double& r : radii) r = spec.r_min + (spec.r_max - spec.r_min) * rng.uniform();
  // largest first: the big spheres find room while the region is empty, the small ones fill
  // the gaps; in drawing order a 6 mm sphere placed late jams RSA near 0.26 in the benchmark's
  // narrow annulus. The positions stay uniformly random.
  std::stable_sort(radii.begin(), radii.end(), [](double a, double b) { return a > b; });

  // cells of one largest diameter (+ clearance), larger when the box would need more than
  // max(2^20, 8 per particle) of them: a huge, nearly empty region (a 1e35 mm box) then costs
  // a bounded grid instead of an overflowing cell count
  double cell = 2.0 * spec.r_max + spec.clearance;
  const Vec3 ext = hi - lo;
  const double max_cells = std::max(double{1 << 20}, 8.0 * static_cast<double>(spec.count));
  double fx = 1.0, fy = 1.0, fz = 1.0;
  for (;;) {
    fx = std::max(1.0, std::floor(ext.x() / cell));
    fy = std::max(1.0, std::floor(ext.y() / cell));
    fz = std::max(1.0, std::floor(ext.z() / cell));
    if (fx * fy * fz <= max_cells) break;
    cell *= 1.25;
  }
  const auto nx = static_cast<std::int64_t>(fx);
  const auto ny = static_cast<std::int64_t>(fy);
  const auto nz = static_cast<std::int64_t>(fz);
  const Vec3 csize(ext.x() / static_cast<double>(nx), ext.y() / static_cast<double>(ny),
                   ext.z() / static_cast<double>(nz));
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx * ny * nz));
  auto cell_of = [&](const Vec3& x, std::int64_t& ix, std::int64_t& iy, std::int64_t& iz) {
    ix = std::clamp(static_cast<std::int64_t>((x.x() - lo.x()) / csize.x()), std::int64_t{0}, nx - 1);
    iy = std::clamp(static_cast<std::int64_t>((x.y() - lo.y()) / csize.y()), std::int64_t{0}, ny - 1);
    iz = std::clamp(static_cast<std::int64_t>((x.z() - lo.z()) / csize.z()), std::int64_t{0}, nz - 1);
  };
  double solid = 0.0;
  for (std::size_t k = 0; k < spec.count; ++k) {
    const double r = radii[k];
    bool placed = false;
    for (std::size_t attempt = 0; attempt < spec.attempts_per_particle && !placed; ++attempt) {
      Vec3 x;
      if (reg.shape == PackingRegion::Shape::box) {
        x = Vec3(rng.uniform(lo.x() + r, hi.x() - r), rng.uniform(lo.y() + r, hi.y() - r),
                 rng.uniform(lo.z() + r, hi.z() - r));
      } else {
        const double a = reg.rho_min + r, b = reg.rho_max - r;
        const double rho = std::sqrt(a * a + (b * b - a * a) * rng.uniform());  // uniform in area
        const double phi = 2.0 * std::numbers::pi * rng.uniform();
        const double z = rng.uniform(reg.z_min + r, reg.z_max - r);
        x = reg.axis_origin + Vec3(rho * std::cos(phi), rho * std::sin(phi), z);
      }
      std::int64_t ix, iy, iz;
      cell_of(x, ix, iy, iz);
      bool clash = false;
      for (std::int64_t dz = -1; dz <= 1 && !clash; ++dz)
        for (std::int64_t dy = -1; dy <= 1 && !clash; ++dy)
          for (std::int64_t dx = -1; dx <= 1 && !clash; ++dx) {
            const std::int64_t cx = ix + dx, cy = iy + dy, cz = iz + dz;
            if (cx < 0 || cy < 0 || cz < 0 || cx >= nx || cy >= ny || cz >= nz) continue;
            for (std::uint32_t q : cells[static_cast<std::size_t>((cz * ny + cy) * nx + cx)]) {
              const double reach = r + out[q].radius + spec.clearance;
              if ((out[q].x - x).squaredNorm() < reach * reach) {
                clash = true;
                break;
              }
            }
          }
      if (!clash) {
        cells[static_cast<std::size_t>((iz * ny + iy) * nx + ix)].push_back(
            static_cast<std::uint32_t>(out.size()));
        out.push_back({x, r});
        solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
        placed = true;
      }
    }
    if (!placed)
      throw SetupError("packing: could not place particle " + std::to_string(k + 1) + " of " +
                       std::to_string(spec.count) + " after " +
                       std::to_string(spec.attempts_per_particle) +
                       " attempts; solid fraction reached " + g(solid / region_volume(reg)) +
                       " (random sequential addition jams near 0.38): enlarge the region or "
                       "place fewer particles");
  }
  return out;
}

}  // namespace thixodem::dem
