// Rigid clump dynamics: torque-free rotation (conservation, analytic symmetric-top precession,
// intermediate-axis instability), free fall, and landing on a spring floor.
#include "clump_test_support.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace thixodem::dem;
using namespace clump_test;

namespace {

constexpr double pi = std::numbers::pi;

// Give the body the angular velocity ω (world frame): L = I_world ω.
void set_omega(ClumpBody& b, const Vector3d& omega) { b.L = clump_inertia_world(b) * omega; }

// Torque-free step (velocity Verlet with zero loads = drift).
void free_step(ClumpBody& b, double dt) {
  clump_clear_loads(b);
  clump_half_kick(b, 0.5 * dt);
  clump_drift(b, dt);
  clump_half_kick(b, 0.5 * dt);
}

Eigen::Matrix3d rotation_error(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) { return A - B; }

// First time the body axis `axis` (0, 1, 2) turns against the angular momentum.
double first_flip_time(double epsilon, double dt, double t_end) {
  ClumpBody b = merge_into_clump(cross_of_seven(Vector3d::Zero(), tilt()));
  const Eigen::Matrix3d R = clump_rotation(b);
  const double Omega = 10.0;
  set_omega(b, R * Vector3d(epsilon * Omega, Omega, epsilon * Omega));
  const Vector3d L_hat = b.L.normalized();
  for (double t = dt; t <= t_end; t += dt) {
    free_step(b, dt);
    if ((b.q * Vector3d::UnitY()).dot(L_hat) < 0.0) return t;
  }
  return -1.0;
}

}  // namespace

TEST_CASE(
    "torque-free clump: angular momentum exact, energy bounded without drift over 100 periods") {
  ClumpBody b = merge_into_clump(cross_of_seven(Vector3d(0.0, 0.0, 0.05), tilt()));
  const Eigen::Matrix3d R0 = clump_rotation(b);
  const Vector3d omega0 = R0 * Vector3d(6.0, 5.0, 6.2);  // generic: far from every axis
  set_omega(b, omega0);
  const Vector3d L0 = b.L;
  const double E0 = clump_kinetic_energy(b);
  const double period = 2.0 * pi / omega0.norm();
  const double dt = period / 100.0;
  const int steps = 100 * 100;
  double max_err_first = 0.0, max_err_last = 0.0, max_L_members = 0.0;
  std::vector<SphereState> members(b.members.size());
  for (int k = 1; k <= steps; ++k) {
    free_step(b, dt);
    const double e = std::abs(clump_kinetic_energy(b) - E0) / E0;
    if (k <= steps / 10) max_err_first = std::max(max_err_first, e);
    if (k > steps - steps / 10) max_err_last = std::max(max_err_last, e);
    if (k % 100 == 0) {
      // angular momentum recomputed from the member spheres' motion about the centre of mass
      clump_member_states(b, members);
      Vector3d L = Vector3d::Zero();
      for (const SphereState& m : members) {
        L += m.mass * (m.x - b.x_com).cross(m.v - b.v_com) +
             0.4 * m.mass * m.radius * m.radius * m.omega;
      }
      max_L_members = std::max(max_L_members, (L - L0).norm() / L0.norm());
    }
  }
  std::printf(
      "torque-free clump, dt = T/100, 100 periods: |dL|/L (members) %.2e, |dE|/E first 10 "
      "periods %.2e, last 10 periods %.2e, |q|-1 %.1e\n",
      max_L_members, max_err_first, max_err_last, std::abs(b.q.norm() - 1.0));
  CHECK((b.L - L0).norm() == 0.0);  // the state variable is never touched by a torque-free step
  CHECK(max_L_members < 1e-12);
  CHECK(max_err_first < 2e-3);
  CHECK(max_err_last < 2e-3);
  CHECK(max_err_last < 1.5 * max_err_first);  // bounded oscillation, no secular drift
  CHECK(std::abs(b.q.norm() - 1.0) < 1e-15);
}

TEST_CASE("torque-free symmetric clump precesses as the analytic free symmetric top") {
  // Two touching spheres: I_∥ = 0.8 m r² (axis e), I_⊥ = 2.8 m r². Free motion:
  //   R(t) = Rot(L̂, |L| t / I_⊥) · R0 · Rot(e_body, ψ̇ t),  ψ̇ = ω_∥ (1 − I_∥/I_⊥).
  const std::vector<SphereState> s = {sphere(1, Vector3d(-r, 0, 0)), sphere(2, Vector3d(r, 0, 0))};
  auto run = [&](int steps_per_precession, double& orientation_error, double& energy_error) {
    ClumpBody b = merge_into_clump(s);
    const Eigen::Matrix3d R0 = clump_rotation(b);
    const double I_par = b.principal_moments[0];
    const double I_perp = b.principal_moments[1];
    const double w_par = 30.0, w_perp = 10.0;
    set_omega(b, R0 * Vector3d(w_par, w_perp, 0.0));
    const double E0 = clump_kinetic_energy(b);
    const double precession = b.L.norm() / I_perp;
    const double psi_dot = w_par * (1.0 - I_par / I_perp);
    const double T_p = 2.0 * pi / precession;
    const double dt = T_p / steps_per_precession;
    const int periods = 20;
    orientation_error = 0.0;
    energy_error = 0.0;
    for (int k = 1; k <= periods * steps_per_precession; ++k) {
      free_step(b, dt);
      energy_error = std::max(energy_error, std::abs(clump_kinetic_energy(b) - E0) / E0);
    }
    const double t = periods * steps_per_precession * dt;
    const Eigen::Matrix3d R_exact =
        Eigen::AngleAxisd(precession * t, b.L.normalized()).toRotationMatrix() * R0 *
        Eigen::AngleAxisd(psi_dot * t, Vector3d::UnitX()).toRotationMatrix();
    orientation_error = rotation_error(clump_rotation(b), R_exact).norm();
  };
  double err_coarse = 0, err_fine = 0, e_coarse = 0, e_fine = 0;
  run(200, err_coarse, e_coarse);
  run(400, err_fine, e_fine);
  std::printf(
      "symmetric top, 20 precession periods: orientation error %.2e (200 steps/period), "
      "%.2e (400), order %.2f; energy error %.2e, %.2e\n",
      err_coarse, err_fine, std::log2(err_coarse / err_fine), e_coarse, e_fine);
  CHECK(err_fine < 5e-3);
  CHECK(std::log2(err_coarse / err_fine) == Approx(2.0).margin(0.15));  // second order
  CHECK(e_fine < 1e-4);
}

TEST_CASE(
    "intermediate-axis (Dzhanibekov) instability: the intermediate axis flips, the others do not") {
  ClumpBody ref = merge_into_clump(cross_of_seven(Vector3d::Zero(), tilt()));
  const Vector3d I = ref.principal_moments;
  const double m = mass_of(r);
  REQUIRE(I[0] == Approx(10.8 * m * r * r).epsilon(1e-12));
  REQUIRE(I[1] == Approx(42.8 * m * r * r).epsilon(1e-12));
  REQUIRE(I[2] == Approx(50.8 * m * r * r).epsilon(1e-12));
  const double Omega = 10.0;
  const double period = 2.0 * pi / Omega;
  const double dt = period / 200.0;
  const double t_end = 20.0 * period;
  const double epsilon = 1e-4;

  // Stable: spin about the minor and the major axis stays put.
  for (int axis : {0, 2}) {
    ClumpBody b = ref;
    Vector3d w_body = Vector3d::Constant(epsilon * Omega);
    w_body[axis] = Omega;
    set_omega(b, clump_rotation(b) * w_body);
    const Vector3d L_hat = b.L.normalized();
    double min_alignment = 1.0;
    for (double t = dt; t <= t_end; t += dt) {
      free_step(b, dt);
      Vector3d e = Vector3d::Zero();
      e[axis] = 1.0;
      min_alignment = std::min(min_alignment, (b.q * e).dot(L_hat));
    }
    std::printf("spin about principal axis %d: min alignment with L over 20 periods %.10f\n", axis,
                min_alignment);
    CHECK(min_alignment > 1.0 - 1e-6);
  }
  // Unstable: spin about the intermediate axis turns over, again and again.
  {
    ClumpBody b = ref;
    set_omega(b, clump_rotation(b) * Vector3d(epsilon * Omega, Omega, epsilon * Omega));
    const Vector3d L_hat = b.L.normalized();
    double min_alignment = 1.0;
    int sign_changes = 0;
    double previous = 1.0;
    for (double t = dt; t <= t_end; t += dt) {
      free_step(b, dt);
      const double a = (b.q * Vector3d::UnitY()).dot(L_hat);
      min_alignment = std::min(min_alignment, a);
      if ((a < 0.0) != (previous < 0.0)) ++sign_changes;
      previous = a;
    }
    std::printf(
        "spin about the intermediate axis: min alignment %.6f, %d sign changes in 20 periods\n",
        min_alignment, sign_changes);
    CHECK(min_alignment < -0.999);
    CHECK(sign_changes >= 2);
  }
  // The growth rate of the perturbation is the linear-stability one,
  //   λ = Ω sqrt((I_2 − I_1)(I_3 − I_2)/(I_1 I_3)):
  // a 100× smaller perturbation delays the first flip by ln(100)/λ.
  const double lambda = Omega * std::sqrt((I[1] - I[0]) * (I[2] - I[1]) / (I[0] * I[2]));
  const double t4 = first_flip_time(1e-4, dt, t_end);
  const double t6 = first_flip_time(1e-6, dt, t_end);
  REQUIRE(t4 > 0.0);
  REQUIRE(t6 > 0.0);
  std::printf(
      "flip delay for a 100x smaller perturbation: %.5f s, linear theory ln(100)/lambda = %.5f s\n",
      t6 - t4, std::log(100.0) / lambda);
  CHECK(t6 - t4 == Approx(std::log(100.0) / lambda).epsilon(0.02));
}

TEST_CASE("a spinning clump falls under gravity like one body of the same mass") {
  std::vector<SphereState> s = {sphere(1, Vector3d(0, 0, 0.1)),
                                sphere(2, Vector3d(2 * r, 0, 0.1), 2 * r),
                                sphere(3, Vector3d(r, 2.5 * r, 0.1), 1.2 * r)};
  s[0].v = Vector3d(0.1, 0.0, 0.3);
  s[1].v = Vector3d(0.1, 0.05, 0.3);
  s[2].v = Vector3d(0.05, 0.0, 0.25);
  s[1].omega = Vector3d(0.0, 0.0, 40.0);
  ClumpBody b = merge_into_clump(s);
  const Vector3d x0 = b.x_com;
  const Vector3d v0 = b.v_com;
  const Vector3d L0 = b.L;
  const double E_rot0 = clump_kinetic_energy(b) - 0.5 * b.mass * v0.squaredNorm();
  const Vector3d g(0.0, 0.0, -9.81);
  const double dt = 1e-4;
  const int steps = 2000;
  std::vector<SphereState> members(b.members.size());
  std::vector<SphereState> prev(b.members.size());
  clump_member_states(b, prev);
  clump_clear_loads(b);  // loads at t = 0, as the engine has them from its previous step
  for (const SphereState& m : prev) clump_add_member_load(b, m.x, m.mass * g, Vector3d::Zero());
  double max_member_velocity_error = 0.0;
  for (int k = 1; k <= steps; ++k) {
    clump_half_kick(b, 0.5 * dt);
    clump_drift(b, dt);
    clump_member_states(b, members);
    clump_clear_loads(b);
    // the engine's way: gravity as a load on every member sphere, reduced to the body
    for (const SphereState& m : members)
      clump_add_member_load(b, m.x, m.mass * g, Vector3d::Zero());
    clump_half_kick(b, 0.5 * dt);
    // member velocity from the body vs the member's own displacement (central difference in time
    // would need the next step; compare the mean velocity over the step with the mid-step value)
    clump_member_states(b, members);
    for (std::size_t i = 0; i < members.size(); ++i) {
      const Vector3d mean_v = (members[i].x - prev[i].x) / dt;
      const Vector3d mid_v = 0.5 * (members[i].v + prev[i].v);
      max_member_velocity_error = std::max(max_member_velocity_error, (mean_v - mid_v).norm());
    }
    prev = members;
  }
  const double t = steps * dt;
  const Vector3d x_exact = x0 + v0 * t + 0.5 * g * t * t;
  const Vector3d v_exact = v0 + g * t;
  const double E_rot = clump_kinetic_energy(b) - 0.5 * b.mass * b.v_com.squaredNorm();
  std::printf(
      "falling clump: |x - x_exact| = %.2e m, |v - v_exact| = %.2e m/s, |dL|/L = %.2e, "
      "member velocity consistency %.2e m/s\n",
      (b.x_com - x_exact).norm(), (b.v_com - v_exact).norm(), (b.L - L0).norm() / L0.norm(),
      max_member_velocity_error);
  // velocity Verlet is exact for a constant force: only rounding remains
  CHECK((b.x_com - x_exact).norm() < 1e-13);
  CHECK((b.v_com - v_exact).norm() < 1e-12);
  CHECK((b.L - L0).norm() <
        1e-12 * L0.norm());  // gravity exerts no torque about the centre of mass
  CHECK(E_rot == Approx(E_rot0).epsilon(1e-3));
  CHECK(max_member_velocity_error < 1e-3 * (v0.norm() + 9.81 * t));
}

TEST_CASE("a symmetric clump lands on a spring floor like its equivalent single body") {
  // Two equal spheres side by side (axis horizontal) hit a floor z = 0 whose contact is a linear
  // spring k per member, with no gravity and no damping. Both members touch at once, so the body
  // is a mass M = 2m on a spring 2k: contact duration π sqrt(M/(2k)), rebound at the impact speed,
  // no rotation.
  const double k = 1000.0;  // N/m, the paper's particle stiffness order
  const double u = 0.1;     // m/s impact speed
  auto drop = [&](const Eigen::Matrix3d& attitude, double& duration, Vector3d& v_after,
                  double& max_energy_error, double& L_after) {
    const Vector3d c(0.0, 0.0, 1.6 * r);  // just above the floor in both attitudes
    const Vector3d a = attitude * Vector3d::UnitX();
    std::vector<SphereState> s = {sphere(1, c - r * a), sphere(2, c + r * a)};
    for (SphereState& p : s) p.v = Vector3d(0.0, 0.0, -u);
    ClumpBody b = merge_into_clump(s);
    const double m = s[0].mass;
    const double dt = pi * std::sqrt(m / k) / 1000.0;
    std::vector<SphereState> members(b.members.size());
    auto loads = [&](double& spring_energy) {
      clump_member_states(b, members);
      clump_clear_loads(b);
      spring_energy = 0.0;
      bool touching = false;
      for (const SphereState& p : members) {
        const double overlap = p.radius - p.x.z();
        if (overlap > 0.0) {
          const Vector3d x_contact(p.x.x(), p.x.y(), 0.0);
          clump_add_contact_force(b, x_contact, Vector3d(0.0, 0.0, k * overlap));
          spring_energy += 0.5 * k * overlap * overlap;
          touching = true;
        }
      }
      return touching;
    };
    double spring = 0.0;
    loads(spring);
    const double E0 = clump_kinetic_energy(b);
    double t = 0.0, t_start = -1.0, t_end = -1.0;
    max_energy_error = 0.0;
    bool was_touching = false;
    for (int step = 0; step < 200000 && t_end < 0.0; ++step) {
      clump_half_kick(b, 0.5 * dt);
      clump_drift(b, dt);
      t += dt;
      const bool touching = loads(spring);
      clump_half_kick(b, 0.5 * dt);
      max_energy_error =
          std::max(max_energy_error, std::abs(clump_kinetic_energy(b) + spring - E0) / E0);
      if (touching && !was_touching && t_start < 0.0) t_start = t;
      if (!touching && was_touching) t_end = t;
      was_touching = touching;
    }
    REQUIRE(t_end > 0.0);
    duration = t_end - t_start;
    v_after = b.v_com;
    L_after = b.L.norm();
  };
  const double m = mass_of(r);
  double duration = 0, energy_error = 0, L_after = 0;
  Vector3d v_after;
  drop(Eigen::Matrix3d::Identity(), duration, v_after, energy_error, L_after);
  const double duration_exact = pi * std::sqrt(2.0 * m / (2.0 * k));
  std::printf(
      "flat landing: contact %.6e s vs pi*sqrt(M/2k) = %.6e s (rel. %.2e), rebound %.6f m/s, "
      "energy error %.2e\n",
      duration, duration_exact, duration / duration_exact - 1.0, v_after.z(), energy_error);
  CHECK(duration == Approx(duration_exact).epsilon(2.5e-3));  // 1000 steps per contact: ±1 step
  CHECK(v_after.z() == Approx(u).epsilon(1e-4));
  CHECK(v_after.head<2>().norm() < 1e-15);
  CHECK(L_after < 1e-20);
  CHECK(energy_error < 1e-4);

  // Tilted landing: one member hits first and the floor torque sets the body turning; the
  // elastic floor gives all the energy back once contact ends.
  double tilted_duration = 0, tilted_energy_error = 0, tilted_L = 0;
  Vector3d tilted_v;
  drop(Eigen::AngleAxisd(0.5, Vector3d::UnitY()).toRotationMatrix(), tilted_duration, tilted_v,
       tilted_energy_error, tilted_L);
  std::printf("tilted landing: energy error %.2e, spin after %.3e kg m2/s\n", tilted_energy_error,
              tilted_L);
  CHECK(tilted_L > 0.0);
  CHECK(tilted_energy_error < 1e-3);
}
