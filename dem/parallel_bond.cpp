// Parallel bond: set-up and per-macro-step operations (the per-step law is inline in the header).
#include "dem/parallel_bond.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace thixodem::dem {

std::string_view to_string(BreakMode mode) noexcept {
  switch (mode) {
    case BreakMode::none:
      return "none";
    case BreakMode::tensile:
      return "tensile";
    case BreakMode::shear:
      return "shear";
    case BreakMode::tensile_and_shear:
      return "tensile_and_shear";
  }
  return "unknown";
}

namespace {
bool positive_finite(double x) { return std::isfinite(x) && x > 0.0; }
}  // namespace

void check_bond_law(const BondLaw& law) {
  if (!positive_finite(law.k_n)) {
    throw std::invalid_argument(
        "bond normal stiffness k_n must be positive and finite (N/m), got " +
        std::to_string(law.k_n));
  }
  if (!positive_finite(law.k_s)) {
    throw std::invalid_argument("bond shear stiffness k_s must be positive and finite (N/m), got " +
                                std::to_string(law.k_s));
  }
  // +inf is allowed: an unbreakable bond.
  if (!(law.sigma_c > 0.0)) {
    throw std::invalid_argument("bond tensile strength sigma_c must be positive (Pa), got " +
                                std::to_string(law.sigma_c));
  }
  if (!(law.tau_c > 0.0)) {
    throw std::invalid_argument("bond shear strength tau_c must be positive (Pa), got " +
                                std::to_string(law.tau_c));
  }
  if (!(law.radius_coefficient > 0.0 && law.radius_coefficient <= 1.0)) {
    throw std::invalid_argument("bond radius coefficient l must lie in (0, 1], got " +
                                std::to_string(law.radius_coefficient));
  }
}

BondGeometry bond_geometry(double r_i, double r_j, double radius_coefficient) {
  if (!positive_finite(r_i) || !positive_finite(r_j)) {
    throw std::invalid_argument("bond: particle radii must be positive and finite");
  }
  const double R = radius_coefficient * std::min(r_i, r_j);
  const double R2 = R * R;
  const double pi = std::numbers::pi;
  return {R, pi * R2, 0.25 * pi * R2 * R2, 0.5 * pi * R2 * R2};
}

BondState create_bond(std::uint32_t i, std::uint32_t j, double r_i, double r_j, const Vec3& n,
                      double t_s, const BondLaw& law) {
  if (i == j) throw std::invalid_argument("bond: a particle cannot be bonded to itself");
  if (!(std::abs(n.norm() - 1.0) < 1e-9)) {
    throw std::invalid_argument("bond: the contact normal must be a unit vector");
  }
  const BondGeometry g = bond_geometry(r_i, r_j, law.radius_coefficient);
  BondState b;
  b.i = i;
  b.j = j;
  b.radius = g.radius;
  b.area = g.area;
  b.I = g.I;
  b.J = g.J;
  b.created_s = t_s;
  b.normal = n;
  return b;  // stress-free: all stored loads are zero
}

void set_bond_stiffness(BondLaw& law, std::span<BondState> bonds, double k_n, double k_s,
                        StoredLoadPolicy policy) {
  BondLaw updated = law;
  updated.k_n = k_n;
  updated.k_s = k_s;
  check_bond_law(updated);
  if (policy == StoredLoadPolicy::rescale) {
    // Total-form reading: every stored load is (its stiffness) × (its displacement), so the
    // displacement is kept and the load follows the stiffness. M_s goes with k_n, M_n with k_s.
    const double fn = k_n / law.k_n;
    const double fs = k_s / law.k_s;
    for (BondState& b : bonds) {
      b.F_n *= fn;
      b.M_s *= fn;
      b.F_s *= fs;
      b.M_n *= fs;
    }
  } else if (policy == StoredLoadPolicy::reset) {
    for (BondState& b : bonds) {
      b.F_n = 0.0;
      b.F_s.setZero();
      b.M_n = 0.0;
      b.M_s.setZero();
    }
  }
  law = updated;
}

double bond_max_angular_frequency(const BondState& b, const BondLaw& law, double m_i, double m_j,
                                  double I_i, double I_j, double arm_i, double arm_j) {
  const double inv_m = 1.0 / m_i + 1.0 / m_j;
  const double inv_I = 1.0 / I_i + 1.0 / I_j;
  const double normal = law.k_n * inv_m;
  const double twist = twisting_stiffness(b, law) * inv_I;
  const double in_plane = law.k_s * (inv_m + arm_i * arm_i / I_i + arm_j * arm_j / I_j) +
                          bending_stiffness(b, law) * inv_I;
  return std::sqrt(std::max({normal, twist, in_plane}));
}

}  // namespace thixodem::dem
