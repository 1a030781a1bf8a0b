// Bonds in motion: small integration loops (velocity Verlet, as the engine will use) checked
// against closed-form dynamics (two-body oscillators) and statics (cantilever beam theory).
#include "bond_test_support.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

using namespace thixodem::dem;
using namespace bond_test;

namespace {

constexpr double pi = std::numbers::pi;

struct Ball {
  Vector3d x = Vector3d::Zero();
  Vector3d v = Vector3d::Zero();
  Vector3d w = Vector3d::Zero();
  Vector3d F = Vector3d::Zero();
  Vector3d T = Vector3d::Zero();
  double r = 0.0;
  double m = 0.0;
  double Ip = 0.0;  // (2/5) m r²
};

Ball make_ball(const Vector3d& x, double r) {
  Ball b;
  b.x = x;
  b.r = r;
  b.m = sphere_mass(r);
  b.Ip = 0.4 * b.m * r * r;
  return b;
}

// Evaluate one bond between balls p (i) and q (j), adding the loads to both.
void apply_bond(BondState& bond, const BondLaw& law, Ball& p, Ball& q, double dt) {
  const Vector3d d = q.x - p.x;
  const double dist = d.norm();
  const double overlap = p.r + q.r - dist;
  BondKinematics kin;
  kin.n = d / dist;
  kin.arm_i = p.r - 0.5 * overlap;
  kin.arm_j = q.r - 0.5 * overlap;
  kin.omega_i = p.w;
  kin.omega_j = q.w;
  kin.v_rel = contact_point_velocity(p.v, q.v, p.w, q.w, kin.n, kin.arm_i, kin.arm_j);
  kin.dt = dt;
  const BondLoad load = step_bond(bond, law, kin);
  q.F += load.force_j;
  p.F -= load.force_j;
  p.T += load.torque_i;
  q.T += load.torque_j;
}

void half_kick(Ball& b, double h) {
  b.v += (h / b.m) * b.F;
  b.w += (h / b.Ip) * b.T;
}

// Period from upward zero crossings of a sampled signal (linear interpolation).
double mean_period(const std::vector<double>& t, const std::vector<double>& s) {
  std::vector<double> crossings;
  for (std::size_t k = 1; k < s.size(); ++k) {
    if (s[k - 1] < 0.0 && s[k] >= 0.0) {
      crossings.push_back(t[k - 1] + (t[k] - t[k - 1]) * (-s[k - 1]) / (s[k] - s[k - 1]));
    }
  }
  REQUIRE(crossings.size() >= 10);
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

}  // namespace

TEST_CASE("bonded two-particle oscillator: normal frequency sqrt(k_n/m_eff)") {
  const BondLaw law{1000.0, 400.0, std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity(), 0.5};
  const Vector3d n = oblique_normal();
  Ball p = make_ball(Vector3d::Zero(), r_small);
  Ball q = make_ball((r_small + r_large) * n, r_large);
  BondState bond = create_bond(0, 1, p.r, q.r, n, 0.0, law);
  const double m_star = p.m * q.m / (p.m + q.m);
  const double omega = std::sqrt(law.k_n / m_star);  // ~5.2e3 rad/s
  const double period = 2.0 * pi / omega;
  const double dt = period / 200.0;
  const double u = 1e-4;  // m/s relative speed: amplitude u/ω ≈ 19 nm, far below the break
  p.v = -u * q.m / (p.m + q.m) * n;
  q.v = u * p.m / (p.m + q.m) * n;
  const double d0 = (q.x - p.x).norm();
  auto energy = [&] {
    return 0.5 * p.m * p.v.squaredNorm() + 0.5 * q.m * q.v.squaredNorm() +
           bond_elastic_energy(bond, law);
  };
  const double E0 = energy();
  double max_energy_error = 0.0;
  std::vector<double> ts, ss;
  const int steps = 200 * 30;
  for (int k = 1; k <= steps; ++k) {
    half_kick(p, 0.5 * dt);
    half_kick(q, 0.5 * dt);
    p.x += dt * p.v;
    q.x += dt * q.v;
    p.F.setZero();
    q.F.setZero();
    p.T.setZero();
    q.T.setZero();
    apply_bond(bond, law, p, q, dt);  // uses v at n+½: ΔU is the true displacement increment
    half_kick(p, 0.5 * dt);
    half_kick(q, 0.5 * dt);
    ts.push_back(k * dt);
    ss.push_back((q.x - p.x).norm() - d0);
    max_energy_error = std::max(max_energy_error, std::abs(energy() - E0) / E0);
  }
  const double omega_measured = 2.0 * pi / mean_period(ts, ss);
  // velocity Verlet's dispersion relation for a linear spring: sin(ω_h dt/2) = ω dt/2
  const double omega_verlet = 2.0 / dt * std::asin(0.5 * omega * dt);
  std::printf(
      "normal oscillator: omega analytic %.6e, measured %.6e (rel. error %.2e; Verlet "
      "theory %.2e), max energy error %.2e\n",
      omega, omega_measured, omega_measured / omega - 1.0, omega_verlet / omega - 1.0,
      max_energy_error);
  CHECK(omega_measured == Approx(omega).epsilon(2e-4));
  CHECK(omega_measured == Approx(omega_verlet).epsilon(2e-6));
  CHECK(max_energy_error < 1e-3);
  // momentum stays zero and no rotation appears in a purely normal motion
  CHECK((p.m * p.v + q.m * q.v).norm() < 1e-18);
  CHECK(p.w.norm() < 1e-12);
  CHECK(q.w.norm() < 1e-12);
}

TEST_CASE("bonded two-particle oscillator: twisting frequency sqrt(k_s R^2/2 (1/I_i + 1/I_j))") {
  const BondLaw law{1000.0, 400.0, std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity(), 0.5};
  const Vector3d n = oblique_normal();
  Ball p = make_ball(Vector3d::Zero(), r_small);
  Ball q = make_ball((r_small + r_large) * n, r_large);
  BondState bond = create_bond(0, 1, p.r, q.r, n, 0.0, law);
  const double K_t = twisting_stiffness(bond, law);
  const double omega = std::sqrt(K_t * (1.0 / p.Ip + 1.0 / q.Ip));
  const double period = 2.0 * pi / omega;
  const double dt = period / 200.0;
  const double spin = 1e-2;  // rad/s relative spin about n, zero total angular momentum
  p.w = -spin * q.Ip / (p.Ip + q.Ip) * n;
  q.w = spin * p.Ip / (p.Ip + q.Ip) * n;
  double twist = 0.0;
  std::vector<double> ts, ss;
  for (int k = 1; k <= 200 * 30; ++k) {
    half_kick(p, 0.5 * dt);
    half_kick(q, 0.5 * dt);
    twist += (q.w - p.w).dot(n) * dt;
    p.F.setZero();
    q.F.setZero();
    p.T.setZero();
    q.T.setZero();
    apply_bond(bond, law, p, q, dt);
    half_kick(p, 0.5 * dt);
    half_kick(q, 0.5 * dt);
    ts.push_back(k * dt);
    ss.push_back(twist);
  }
  const double omega_measured = 2.0 * pi / mean_period(ts, ss);
  std::printf("twisting oscillator: omega analytic %.6e, measured %.6e (rel. error %.2e)\n", omega,
              omega_measured, omega_measured / omega - 1.0);
  CHECK(omega_measured == Approx(omega).epsilon(2e-4));
  CHECK(bond.F_s.norm() < 1e-18);  // spin about n creates no shear
  CHECK(std::abs(bond.F_n) < 1e-18);
}

TEST_CASE("bonded cantilever of 11 spheres against beam theory (tip load, clamped root)") {
  // Chain of N = 10 bonds between 11 touching equal spheres along x, sphere 0 clamped, a
  // transverse force F on the tip sphere. Statics of rigid spheres joined at their contact
  // points by the bond springs (docs/BONDS_CLUMPS.md §cantilever):
  //   bending moment at bond k: M_k = F (x_N − c_k) = 2rF (N − k + ½)  →  Δφ_k = M_k / K_b
  //   shear slip at every bond: F / k_s,   with K_b = k_n R̄²/4 (convention 5)
  //   tip deflection  δ_chain = (r² F / K_b) N (4N² − 1)/3 + N F / k_s        (exact, discrete)
  //   tip rotation    φ_N     = (r F / K_b) N²
  // A continuous beam of length L = 2rN with EI = 2r K_b (one rotational spring per segment):
  //   δ_beam = F L³/(3 EI) + N F/k_s  (Euler–Bernoulli + shear), φ_beam = F L²/(2 EI);
  //   δ_chain/δ_beam − 1 = −1/(4N²) (bending part): tolerance 0.3 % for N = 10.
  const int N = 10;
  const double r = r_small;
  const BondLaw law{1000.0, 400.0, std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity(), 0.5};
  std::vector<Ball> balls;
  for (int k = 0; k <= N; ++k) balls.push_back(make_ball(Vector3d(2.0 * r * k, 0.0, 0.0), r));
  std::vector<BondState> bonds;
  for (int k = 0; k < N; ++k) {
    bonds.push_back(create_bond(static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k + 1), r,
                                r, Vector3d::UnitX(), 0.0, law));
  }
  const double F = 1e-7;  // N: tip deflection ~2 µm = 7e-5 L (linear regime)
  const double K_b = bending_stiffness(bonds[0], law);
  const double delta_chain = r * r * F / K_b * N * (4.0 * N * N - 1.0) / 3.0 + N * F / law.k_s;
  const double phi_chain = r * F / K_b * N * N;
  const double L = 2.0 * r * N;
  const double EI = 2.0 * r * K_b;
  const double delta_beam = F * L * L * L / (3.0 * EI) + N * F / law.k_s;
  const double delta_euler_bernoulli = F * L * L * L / (3.0 * EI);
  const double phi_beam = F * L * L / (2.0 * EI);

  // Damped dynamic relaxation: mass-proportional damping c ≈ 2ω₁ (critical for the first mode,
  // ω₁ ≈ sqrt((F/δ)/(0.24 M)) ≈ 20 rad/s), velocity Verlet with dt well below the fastest mode
  // (≈ 1.5e4 rad/s, the spheres' rotation against the shear springs).
  const double dt = 1e-5;
  const double c = 40.0;
  std::vector<double> phi(balls.size(), 0.0);
  const int steps = 150000;  // 1.5 s ≈ 30/ω₁
  double tip_previous = 0.0;
  for (int s = 1; s <= steps; ++s) {
    for (std::size_t k = 1; k < balls.size(); ++k) {
      half_kick(balls[k], 0.5 * dt);
      balls[k].x += dt * balls[k].v;
      phi[k] += dt * balls[k].w.z();
    }
    for (Ball& b : balls) {
      b.F.setZero();
      b.T.setZero();
    }
    for (int k = 0; k < N; ++k) {
      apply_bond(bonds[static_cast<std::size_t>(k)], law, balls[static_cast<std::size_t>(k)],
                 balls[static_cast<std::size_t>(k + 1)], dt);
    }
    balls.back().F.y() += F;
    for (std::size_t k = 1; k < balls.size(); ++k) {
      balls[k].F -= c * balls[k].m * balls[k].v;
      balls[k].T -= c * balls[k].Ip * balls[k].w;
      half_kick(balls[k], 0.5 * dt);
    }
    if (s == steps - 10000) tip_previous = balls.back().x.y();
  }
  const double tip = balls.back().x.y();
  double max_speed = 0.0;
  for (const Ball& b : balls) max_speed = std::max(max_speed, b.v.norm());
  std::printf(
      "cantilever N=%d: tip deflection %.6e m, discrete statics %.6e (rel. %.2e), beam "
      "theory %.6e (rel. %.2e), Euler-Bernoulli %.6e (rel. %.2e); tip rotation %.6e vs "
      "%.6e (rel. %.2e)\n",
      N, tip, delta_chain, tip / delta_chain - 1.0, delta_beam, tip / delta_beam - 1.0,
      delta_euler_bernoulli, tip / delta_euler_bernoulli - 1.0, phi.back(), phi_chain,
      phi.back() / phi_chain - 1.0);
  std::printf(
      "cantilever relaxation: tip change over the last 10000 steps %.2e m, max speed %.2e m/s\n",
      tip - tip_previous, max_speed);
  REQUIRE(std::abs(tip - tip_previous) < 1e-7 * tip);  // relaxed
  CHECK(max_speed < 1e-9);
  CHECK(tip == Approx(delta_chain).epsilon(1e-5));
  CHECK(phi.back() == Approx(phi_chain).epsilon(1e-5));
  CHECK(phi_chain ==
        Approx(phi_beam).epsilon(1e-14));  // the tip rotation has no discreteness error
  CHECK(tip == Approx(delta_beam).epsilon(3e-3));
  CHECK(tip == Approx(delta_euler_bernoulli).epsilon(3e-3));
  // the axial force stays negligible and the root carries the whole load
  for (const BondState& b : bonds)
    CHECK(std::abs(b.F_n) < 1e-3 * F);  // ~F·φ from the tilted normals
  CHECK(bonds.front().F_s.norm() == Approx(F).epsilon(1e-5));
}

TEST_CASE(
    "bond frequency bound for the time step covers the pair's 12x12 linearised eigenfrequencies") {
  // The stiffness matrix K of a stress-free bond is read off step_bond column by column (unit
  // increments of each of the 12 translational/rotational coordinates); the largest ω² of
  // K x = ω² M x must not exceed bond_max_angular_frequency², which is derived by hand.
  const BondLaw law{1000.0, 400.0, std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity(), 0.5};
  const Vector3d n = oblique_normal();
  const Ball p = make_ball(Vector3d::Zero(), r_small);
  const Ball q = make_ball((r_small + r_large) * n, r_large);
  Eigen::Matrix<double, 12, 12> K;
  const double eps = 1e-9;  // m or rad per unit "step"
  for (int c = 0; c < 12; ++c) {
    BondState b = create_bond(0, 1, p.r, q.r, n, 0.0, law);
    Vector3d v_i = Vector3d::Zero(), v_j = Vector3d::Zero(), w_i = Vector3d::Zero(),
             w_j = Vector3d::Zero();
    Vector3d* dof[4] = {&v_i, &v_j, &w_i, &w_j};
    (*dof[c / 3])[c % 3] = eps;  // with dt = 1 the velocity is the increment
    const BondLoad load = step_bond(b, law, pair_kinematics(n, p.r, q.r, v_i, v_j, w_i, w_j, 1.0));
    Eigen::Matrix<double, 12, 1> f;
    f << -load.force_j, load.force_j, load.torque_i, load.torque_j;
    K.col(c) = -f / eps;
  }
  CHECK((K - K.transpose()).norm() < 1e-9 * K.norm());  // a conservative spring set
  Eigen::Matrix<double, 12, 1> inv_sqrt_m;
  inv_sqrt_m << Vector3d::Constant(1.0 / std::sqrt(p.m)), Vector3d::Constant(1.0 / std::sqrt(q.m)),
      Vector3d::Constant(1.0 / std::sqrt(p.Ip)), Vector3d::Constant(1.0 / std::sqrt(q.Ip));
  const Eigen::Matrix<double, 12, 12> A =
      inv_sqrt_m.asDiagonal() * (0.5 * (K + K.transpose())) * inv_sqrt_m.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> eig(A);
  const double omega_max = std::sqrt(eig.eigenvalues().maxCoeff());
  const BondState b = create_bond(0, 1, p.r, q.r, n, 0.0, law);
  const double bound = bond_max_angular_frequency(b, law, p.m, q.m, p.Ip, q.Ip, p.r, q.r);
  std::printf(
      "bonded pair: highest eigenfrequency %.6e rad/s, bound %.6e (ratio %.4f); six zero "
      "modes: smallest |omega^2| %.2e\n",
      omega_max, bound, bound / omega_max, eig.eigenvalues().cwiseAbs().minCoeff());
  CHECK(bound >= omega_max * (1.0 - 1e-9));
  CHECK(bound <= 1.05 * omega_max);  // and tight: bending adds little to the shear–rolling mode
  // rigid-body modes: 3 translations + 3 rotations of the pair carry no stiffness
  int zero_modes = 0;
  for (int k = 0; k < 12; ++k)
    zero_modes += eig.eigenvalues()[k] < 1e-9 * eig.eigenvalues().maxCoeff() ? 1 : 0;
  CHECK(zero_modes == 6);
}
