// The stored shear force and bending moment must turn with the contact plane: a bonded pair in
// rigid-body rotation carries the same loads in its own frame (objectivity), and the rotation
// itself must not create any load.
#include "bond_test_support.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

using namespace thixodem::dem;
using namespace bond_test;

namespace {

struct RigidRotationResult {
  double shear_error;   // |F_s − R F_s0| / |F_s0|
  double moment_error;  // |M_s − R M_s0| / |M_s0|
  double shear_magnitude_error;
  double normal_force_change;  // |F_n − F_n0| / |F_n0|
  double twist_change;         // |M_n − M_n0| / |M_n0|
  double max_v_rel;            // largest relative contact velocity seen, m/s
  double out_of_plane;         // |F_s·n| / |F_s| at the end
};

// Pre-load a bond (tension, slip, bending and twist), then turn the touching pair rigidly by a
// quarter turn about `axis` through the mid-point, in `steps` steps.
RigidRotationResult rotate_pair_rigidly(const Vector3d& axis, int steps) {
  const BondLaw law = series1_law();
  const Vector3d n0 = oblique_normal();
  const Vector3d t0 = perpendicular_to(n0);
  const double r = r_small;
  BondState b = create_bond(0, 1, r, r, n0, 0.0, law);
  const double dt = 1e-4;
  (void)step_bond(b, law,
                  pair_kinematics(n0, r, r, Vector3d::Zero(), (0.2e-6 * n0 + 0.03e-6 * t0) / dt,
                                  Vector3d::Zero(), 2e-4 / dt * (0.3 * n0 + t0.cross(n0)), dt));
  const Vector3d Fs0 = b.F_s;
  const Vector3d Ms0 = b.M_s;
  const double Fn0 = b.F_n;
  const double Mn0 = b.M_n;

  const Vector3d centre(0.02, -0.01, 0.03);
  const Vector3d xi0 = centre - r * n0;
  const Vector3d xj0 = centre + r * n0;
  const double total_angle = 0.5 * std::numbers::pi;
  const double Omega = total_angle / (steps * dt);
  const Vector3d w = Omega * axis.normalized();
  RigidRotationResult res{};
  for (int k = 1; k <= steps; ++k) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(Omega * k * dt, axis.normalized()).toRotationMatrix();
    const Vector3d xi = centre + R * (xi0 - centre);
    const Vector3d xj = centre + R * (xj0 - centre);
    const Vector3d n = (xj - xi).normalized();
    const Vector3d vi = w.cross(xi - centre);
    const Vector3d vj = w.cross(xj - centre);
    const BondKinematics kin = pair_kinematics(n, r, r, vi, vj, w, w, dt);
    res.max_v_rel = std::max(res.max_v_rel, kin.v_rel.norm());
    const BondLoad load = step_bond(b, law, kin);
    (void)load;
  }
  const Eigen::Matrix3d R = Eigen::AngleAxisd(total_angle, axis.normalized()).toRotationMatrix();
  res.shear_error = (b.F_s - R * Fs0).norm() / Fs0.norm();
  res.moment_error = (b.M_s - R * Ms0).norm() / Ms0.norm();
  res.shear_magnitude_error = std::abs(b.F_s.norm() - Fs0.norm()) / Fs0.norm();
  res.normal_force_change = std::abs(b.F_n - Fn0) / std::abs(Fn0);
  res.twist_change = std::abs(b.M_n - Mn0) / std::abs(Mn0);
  res.out_of_plane = std::abs(b.F_s.dot(b.normal)) / b.F_s.norm();
  return res;
}

}  // namespace

TEST_CASE(
    "stored shear force and bending moment turn with the pair under rigid rotation (axis in the "
    "contact plane)") {
  // Rotation about an axis perpendicular to n: the minimal rotation n_old → n_new is exact.
  const Vector3d n0 = oblique_normal();
  const RigidRotationResult r = rotate_pair_rigidly(perpendicular_to(n0), 1000);
  std::printf(
      "rigid rotation, axis in the contact plane: |dF_s|/|F_s| = %.2e, |dM_s|/|M_s| = %.2e\n",
      r.shear_error, r.moment_error);
  CHECK(r.max_v_rel < 1e-15);  // rigid motion: no relative velocity at the contact point
  // exact up to rounding: ~1e-15 per step over 1000 steps
  CHECK(r.shear_error < 1e-11);
  CHECK(r.moment_error < 1e-11);
  CHECK(r.shear_magnitude_error < 1e-11);
  CHECK(r.normal_force_change < 1e-12);
  CHECK(r.twist_change < 1e-12);
  CHECK(r.out_of_plane < 1e-13);
}

TEST_CASE("stored shear force and bending moment turn with the pair under rigid spin about n") {
  // Spin about the line of centres: only the mean-spin twist of the contact plane acts
  // (Cayley rotation, angle error θ³/12 per step: ~3e-7 in total for 1000 steps of a quarter turn).
  const RigidRotationResult r = rotate_pair_rigidly(oblique_normal(), 1000);
  std::printf("rigid rotation about n: |dF_s|/|F_s| = %.2e, |dM_s|/|M_s| = %.2e\n", r.shear_error,
              r.moment_error);
  CHECK(r.max_v_rel < 1e-15);
  CHECK(r.shear_error < 1e-6);
  CHECK(r.moment_error < 1e-6);
  CHECK(r.shear_magnitude_error < 1e-11);
  CHECK(r.normal_force_change < 1e-12);
  CHECK(r.twist_change < 1e-12);
}

TEST_CASE("stored loads under rigid rotation about a general axis converge at second order in dt") {
  const Vector3d n0 = oblique_normal();
  const Vector3d axis = (n0 + 1.5 * perpendicular_to(n0)).normalized();
  const RigidRotationResult coarse = rotate_pair_rigidly(axis, 250);
  const RigidRotationResult fine = rotate_pair_rigidly(axis, 1000);
  std::printf(
      "rigid rotation, general axis: error %.2e (250 steps), %.2e (1000 steps), order %.2f\n",
      coarse.shear_error, fine.shear_error,
      std::log(coarse.shear_error / fine.shear_error) / std::log(4.0));
  CHECK(fine.max_v_rel < 1e-15);
  CHECK(fine.shear_error < 1e-6);
  CHECK(fine.moment_error < 1e-6);
  CHECK(fine.shear_magnitude_error < 1e-11);  // a rotation: magnitudes are kept exactly
  CHECK(coarse.shear_error / fine.shear_error > 16.0 * 0.8);  // ≥ second order
  CHECK(fine.normal_force_change < 1e-12);
  CHECK(fine.twist_change < 1e-12);
  CHECK(fine.out_of_plane < 1e-13);  // the stored force stays in the contact plane
}

TEST_CASE("rotate_with_contact_plane: minimal rotation takes n_old to n_new and keeps lengths") {
  const Vector3d n_old = oblique_normal();
  const Vector3d axis = perpendicular_to(n_old);
  const double angle = 0.3;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  const Vector3d n_new = R * n_old;
  Vector3d a = n_old.cross(axis);  // in the old plane
  Vector3d b = 2.5 * axis;         // on the rotation axis: must stay put
  const Vector3d a_expected = R * a;
  (void)n_new;
  rotate_with_contact_plane(a, b, n_old, n_new, 0.0);
  CHECK((a - a_expected).norm() < 1e-15);
  CHECK((b - 2.5 * axis).norm() < 1e-15);
  // pure twist: angle 2·atan(twist/2) about n_new
  Vector3d c = axis;
  Vector3d d = n_old.cross(axis);
  const double twist = 0.1;
  rotate_with_contact_plane(c, d, n_old, n_old, twist);
  const double cayley_angle = 2.0 * std::atan(0.5 * twist);
  const Eigen::Matrix3d T = Eigen::AngleAxisd(cayley_angle, n_old).toRotationMatrix();
  CHECK((c - T * axis).norm() < 1e-15);
  CHECK((d - T * n_old.cross(axis)).norm() < 1e-15);
  CHECK(cayley_angle == Approx(twist - twist * twist * twist / 12.0).epsilon(1e-5));
}
