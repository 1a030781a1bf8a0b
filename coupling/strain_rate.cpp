#include "coupling/strain_rate.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace thixodem::coupling {
namespace {

// A uniform grid over the start configuration: particles sorted by cell key, so the neighbours
// of a particle are found in the 27 cells around its own.
struct CellIndex {
  double h = 1.0;
  dem::Vec3 lo = dem::Vec3::Zero();
  std::int64_t nx = 1, ny = 1, nz = 1;
  std::vector<std::uint32_t> order;   // particle indices sorted by cell
  std::vector<std::uint32_t> start;   // first entry of each cell in `order` (size cells + 1)

  std::int64_t cell_of(const dem::Vec3& x, std::int64_t& cx, std::int64_t& cy,
                       std::int64_t& cz) const {
    cx = std::clamp<std::int64_t>(static_cast<std::int64_t>((x.x() - lo.x()) / h), 0, nx - 1);
    cy = std::clamp<std::int64_t>(static_cast<std::int64_t>((x.y() - lo.y()) / h), 0, ny - 1);
    cz = std::clamp<std::int64_t>(static_cast<std::int64_t>((x.z() - lo.z()) / h), 0, nz - 1);
    return (cz * ny + cy) * nx + cx;
  }
};

CellIndex build_cells(std::span<const dem::Vec3> x, double h) {
  CellIndex c;
  c.h = h;
  dem::Vec3 lo = x[0], hi = x[0];
  for (const dem::Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  c.lo = lo;
  // a cell count bounded by the particle count: a sparse cloud gets larger cells, never more
  // cells than particles (so memory is O(N) whatever the positions)
  const dem::Vec3 span = hi - lo;
  auto cells_along = [&](double s) { return std::max<std::int64_t>(1, static_cast<std::int64_t>(s / h) + 1); };
  while (static_cast<double>(cells_along(span.x())) * static_cast<double>(cells_along(span.y())) *
             static_cast<double>(cells_along(span.z())) >
         4.0 * static_cast<double>(x.size()) + 64.0)
    h *= 1.5;
  c.h = h;
  c.nx = cells_along(span.x());
  c.ny = cells_along(span.y());
  c.nz = cells_along(span.z());
  const auto cells = static_cast<std::size_t>(c.nx * c.ny * c.nz);
  std::vector<std::uint32_t> key(x.size());
  c.start.assign(cells + 1, 0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::int64_t cx, cy, cz;
    key[i] = static_cast<std::uint32_t>(c.cell_of(x[i], cx, cy, cz));
    ++c.start[key[i] + 1];
  }
  std::partial_sum(c.start.begin(), c.start.end(), c.start.begin());
  c.order.resize(x.size());
  std::vector<std::uint32_t> fill(c.start.begin(), c.start.end() - 1);
  for (std::size_t i = 0; i < x.size(); ++i) c.order[fill[key[i]]++] = static_cast<std::uint32_t>(i);
  return c;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("strain_rate_from_displacements: " + what);
}

}  // namespace

double shear_rate_magnitude(const Eigen::Matrix3d& D) {
  const Eigen::Matrix3d Dd = D - (D.trace() / 3.0) * Eigen::Matrix3d::Identity();
  return std::sqrt(2.0 * Dd.cwiseProduct(Dd).sum());
}

StrainRateField strain_rate_from_displacements(std::span<const dem::Vec3> x_begin,
                                               std::span<const dem::Vec3> x_end,
                                               std::span<const double> radius,
                                               std::span<const double> mass, double window_s,
                                               const StrainRateOptions& options) {
  const std::size_t n = x_begin.size();
  require(x_end.size() == n && radius.size() == n && mass.size() == n,
          "positions, radii and masses must have one entry per particle");
  require(std::isfinite(window_s) && window_s > 0.0, "the window must be a finite time > 0 s");
  require(std::isfinite(options.neighbour_factor) && options.neighbour_factor > 0.5,
          "neighbour_factor must be > 0.5 (neighbours are within factor·(r_i + r_j))");
  require(options.min_neighbours >= 3, "min_neighbours must be at least 3 (three dimensions)");
  require(options.min_condition > 0.0 && options.min_condition < 1.0,
          "min_condition must be in (0, 1)");
  StrainRateField out;
  out.shear_rate_per_s.assign(n, std::numeric_limits<double>::quiet_NaN());
  if (n == 0) return out;
  double r_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    require(x_begin[i].allFinite() && x_end[i].allFinite(), "non-finite particle position");
    require(std::isfinite(radius[i]) && radius[i] > 0.0 && std::isfinite(mass[i]) && mass[i] > 0.0,
            "radii and masses must be finite and > 0");
    r_max = std::max(r_max, radius[i]);
  }
  const double f = options.neighbour_factor;
  const CellIndex cells = build_cells(x_begin, 2.0 * f * r_max);

  for (std::size_t i = 0; i < n; ++i) {
    const dem::Vec3 xi = x_begin[i];
    const dem::Vec3 xi1 = x_end[i];
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();  // Σ d dᵀ
    Eigen::Matrix3d B = Eigen::Matrix3d::Zero();  // Σ d' dᵀ
    std::size_t count = 0;
    std::int64_t cx, cy, cz;
    cells.cell_of(xi, cx, cy, cz);
    for (std::int64_t z = std::max<std::int64_t>(0, cz - 1); z <= std::min(cells.nz - 1, cz + 1); ++z)
      for (std::int64_t y = std::max<std::int64_t>(0, cy - 1); y <= std::min(cells.ny - 1, cy + 1); ++y)
        for (std::int64_t x = std::max<std::int64_t>(0, cx - 1); x <= std::min(cells.nx - 1, cx + 1); ++x) {
          const auto c = static_cast<std::size_t>((z * cells.ny + y) * cells.nx + x);
          for (std::uint32_t e = cells.start[c]; e < cells.start[c + 1]; ++e) {
            const std::uint32_t j = cells.order[e];
            if (j == i) continue;
            const dem::Vec3 d = x_begin[j] - xi;
            const double reach = f * (radius[i] + radius[j]);
            if (d.squaredNorm() >= reach * reach) continue;
            const dem::Vec3 d1 = x_end[j] - xi1;
            A.noalias() += d * d.transpose();
            B.noalias() += d1 * d.transpose();
            ++count;
          }
        }
    if (count < options.min_neighbours) continue;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig_A(A, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d lam = eig_A.eigenvalues();  // ascending
    if (!(lam(0) > options.min_condition * lam(2))) continue;
    const Eigen::Matrix3d F = B * A.inverse();
    // polar decomposition F = R U: U = √(FᵀF) removes the rigid rotation
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig_C(F.transpose() * F);
    const Eigen::Vector3d c = eig_C.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    const Eigen::Matrix3d U = eig_C.eigenvectors() * c.asDiagonal() * eig_C.eigenvectors().transpose();
    const Eigen::Matrix3d D = (U - Eigen::Matrix3d::Identity()) / window_s;
    out.shear_rate_per_s[i] = shear_rate_magnitude(D);
  }

  // mass-weighted mean and 90th percentile over the fitted particles
  std::vector<std::uint32_t> fitted;
  fitted.reserve(n);
  double m_sum = 0.0, m_rate = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(out.shear_rate_per_s[i])) {
      fitted.push_back(static_cast<std::uint32_t>(i));
      m_sum += mass[i];
      m_rate += mass[i] * out.shear_rate_per_s[i];
    }
  out.fitted = fitted.size();
  out.not_fitted = n - fitted.size();
  if (fitted.empty()) return out;
  out.mean_per_s = m_rate / m_sum;
  std::sort(fitted.begin(), fitted.end(), [&](std::uint32_t a, std::uint32_t b) {
    return out.shear_rate_per_s[a] < out.shear_rate_per_s[b];
  });
  double cum = 0.0;
  out.p90_per_s = out.shear_rate_per_s[fitted.back()];
  for (std::uint32_t k : fitted) {
    cum += mass[k];
    if (cum >= 0.9 * m_sum) {
      out.p90_per_s = out.shear_rate_per_s[k];
      break;
    }
  }
  return out;
}

}  // namespace thixodem::coupling
