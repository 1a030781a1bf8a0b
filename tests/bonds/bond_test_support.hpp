#pragma once
// Shared set-up for the bond tests: the paper's series-1 bond parameters (Table 4, read with
// audit convention 5) and a helper that prescribes a relative motion of a bonded pair.
#include "dem/parallel_bond.hpp"

#include <Eigen/Core>

#include <cmath>
#include <numbers>

namespace bond_test {

using Eigen::Vector3d;
using thixodem::dem::BondKinematics;
using thixodem::dem::BondLaw;

// Table 4, series 1 at rest time 0: k_n0 = 1000, k_s0 = 400 (N/m), σ_c = 550 Pa, τ_c = 22 Pa, l =
// 0.5.
inline BondLaw series1_law() { return BondLaw{1000.0, 400.0, 550.0, 22.0, 0.5}; }

inline constexpr double r_small = 1.5e-3;  // m, smallest radius of Table 3
inline constexpr double r_large = 3.0e-3;  // m
inline constexpr double rho_s1 = 2897.0;   // kg/m³, series 1 (audit §C)

inline double sphere_mass(double r, double rho = rho_s1) {
  return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

// An oblique unit normal, so that no test relies on axis-aligned arithmetic.
inline Vector3d oblique_normal() { return Vector3d(1.0, 2.0, 2.0) / 3.0; }
// A unit vector perpendicular to n.
inline Vector3d perpendicular_to(const Vector3d& n) {
  const Vector3d trial = std::abs(n.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  return (trial - trial.dot(n) * n).normalized();
}

// Kinematics of a pair of touching spheres (radii r_i, r_j, fixed normal n) moving with the
// given velocities and spins.
inline BondKinematics pair_kinematics(const Vector3d& n, double r_i, double r_j,
                                      const Vector3d& v_i, const Vector3d& v_j, const Vector3d& w_i,
                                      const Vector3d& w_j, double dt) {
  BondKinematics k;
  k.n = n;
  k.arm_i = r_i;
  k.arm_j = r_j;
  k.omega_i = w_i;
  k.omega_j = w_j;
  k.v_rel = thixodem::dem::contact_point_velocity(v_i, v_j, w_i, w_j, n, r_i, r_j);
  k.dt = dt;
  return k;
}

}  // namespace bond_test
