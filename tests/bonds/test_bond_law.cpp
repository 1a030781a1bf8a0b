// Parallel bond: geometry, stiffness convention, the four springs and the break criteria.
// Expected values come from the closed forms of Potyondy & Cundall (2004) with audit
// convention 5 and from the numbers printed in physics-audit.md §C.
#include "bond_test_support.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

using namespace thixodem::dem;
using namespace bond_test;

namespace {
constexpr double pi = std::numbers::pi;
}

TEST_CASE("bond geometry follows convention 5: R = l min(r_i, r_j), A, I, J (Table 4, l = 0.5)") {
  const BondGeometry g = bond_geometry(r_small, r_large, 0.5);
  const double R = 0.75e-3;
  CHECK(g.radius == Approx(R).epsilon(1e-15));
  CHECK(g.area == Approx(pi * R * R).epsilon(1e-15));
  CHECK(g.I == Approx(pi * R * R * R * R / 4.0).epsilon(1e-15));
  CHECK(g.J == Approx(pi * R * R * R * R / 2.0).epsilon(1e-15));
  // physics-audit.md §C: A_b = 1.767e-6 m², I = 2.49e-13 m⁴, J = 4.97e-13 m⁴.
  CHECK(g.area == Approx(1.767e-6).epsilon(1e-3));
  CHECK(g.I == Approx(2.49e-13).epsilon(2e-3));
  CHECK(g.J == Approx(4.97e-13).epsilon(1e-3));
  // Point stiffnesses of the moment springs: k̄ = k/A in k̄_n I and k̄_s J.
  const BondLaw law = series1_law();
  const BondState b = create_bond(0, 1, r_large, r_small, oblique_normal(), 0.0, law);
  CHECK(bending_stiffness(b, law) == Approx(law.k_n / g.area * g.I).epsilon(1e-14));
  CHECK(twisting_stiffness(b, law) == Approx(law.k_s / g.area * g.J).epsilon(1e-14));
}

TEST_CASE("bond is created stress-free and remembers pair, normal and time") {
  const BondLaw law = series1_law();
  const BondState b = create_bond(7, 3, r_small, r_small, oblique_normal(), 12.5, law);
  CHECK(b.i == 7);
  CHECK(b.j == 3);
  CHECK(b.status == BondStatus::intact);
  CHECK(b.break_mode == BreakMode::none);
  CHECK(b.created_s == 12.5);
  CHECK(b.F_n == 0.0);
  CHECK(b.F_s.norm() == 0.0);
  CHECK(b.M_n == 0.0);
  CHECK(b.M_s.norm() == 0.0);
  CHECK((b.normal - oblique_normal()).norm() == 0.0);
  const BondStress s = bond_stress(b, law);
  CHECK(s.sigma == 0.0);
  CHECK(s.tau == 0.0);
  CHECK(s.mode == BreakMode::none);
  CHECK(bond_elastic_energy(b, law) == 0.0);
}

TEST_CASE(
    "slow tension: F_n = -k_n stretch (N/m), tensile break at sigma_c within one step, unbonded "
    "after") {
  const BondLaw law = series1_law();
  const Vector3d n = oblique_normal();
  BondState b = create_bond(0, 1, r_small, r_small, n, 0.0, law);
  const double dt = 1e-4;
  const double v = 1e-5;  // m/s: 1 nm per step, ~970 steps to the break
  const double stretch_per_step = v * dt;
  const double stretch_break = law.sigma_c * b.area / law.k_n;  // σ = k_n s / A = σ_c
  // physics-audit.md §C: break force σ_c A_b = 9.72e-4 N, break stretch 0.97 µm at k_n0.
  REQUIRE(law.sigma_c * b.area == Approx(9.72e-4).epsilon(1e-3));
  REQUIRE(stretch_break == Approx(0.97e-6).epsilon(3e-3));

  double stretch = 0.0;
  double sigma_previous = 0.0;
  int steps = 0;
  BondStress s;
  for (;;) {
    // j moves away from i along n; no rotation.
    const BondKinematics kin = pair_kinematics(n, r_small, r_small, Vector3d::Zero(), v * n,
                                               Vector3d::Zero(), Vector3d::Zero(), dt);
    const BondLoad load = step_bond(b, law, kin);
    stretch += stretch_per_step;
    ++steps;
    // the adopted convention: force = k_n [N/m] × displacement, pulling j back towards i
    REQUIRE(b.F_n == Approx(-law.k_n * stretch).epsilon(1e-10));
    REQUIRE((load.force_j - b.F_n * n).norm() <= 1e-15);
    REQUIRE(load.torque_i.norm() <= 1e-18);
    REQUIRE(load.torque_j.norm() <= 1e-18);
    s = bond_stress(b, law);
    REQUIRE(s.sigma == Approx(law.k_n * stretch / b.area).epsilon(1e-10));
    REQUIRE(s.tau == Approx(0.0).margin(1e-9));
    if (s.mode != BreakMode::none) break;
    sigma_previous = s.sigma;
    REQUIRE(steps < 5000);
  }
  CHECK(s.mode == BreakMode::tensile);
  CHECK(s.sigma_ratio >= 1.0);
  CHECK(sigma_previous < law.sigma_c);
  // break within one step's increment of σ_c: σ − σ_c < k_n v dt / A
  const double sigma_increment = law.k_n * stretch_per_step / b.area;
  CHECK(s.sigma - law.sigma_c < sigma_increment);
  CHECK(stretch - stretch_break < stretch_per_step);
  CHECK(stretch >= stretch_break * (1.0 - 1e-12));

  // The break is applied after the force loop; from then on the bond carries nothing, whatever
  // the motion (the engine falls back to the viscous contact law).
  mark_broken(b, s.mode, steps * dt);
  CHECK(b.status == BondStatus::broken);
  CHECK(b.break_mode == BreakMode::tensile);
  CHECK(b.broken_s == Approx(steps * dt));
  CHECK(bond_elastic_energy(b, law) == 0.0);
  for (int k = 0; k < 100; ++k) {
    const BondKinematics kin = pair_kinematics(n, r_small, r_small, Vector3d::Zero(), -v * n,
                                               Vector3d(1, 2, 3), Vector3d(-3, 1, 0), dt);
    const BondLoad load = step_bond(b, law, kin);
    REQUIRE(load.force_j.norm() == 0.0);
    REQUIRE(load.torque_i.norm() == 0.0);
    REQUIRE(load.torque_j.norm() == 0.0);
  }
  CHECK(b.F_n == 0.0);
}

TEST_CASE("compression is negative sigma: a compressed bond never breaks in tension") {
  const BondLaw law = series1_law();
  const Vector3d n = oblique_normal();
  BondState b = create_bond(0, 1, r_small, r_small, n, 0.0, law);
  // push j into i by 0.2 mm, about 200 times the tensile break stretch
  const double dt = 1e-3;
  const double v = -2e-4;  // m/s over 1 s
  for (int k = 0; k < 1000; ++k) {
    (void)step_bond(b, law,
                    pair_kinematics(n, r_small, r_small, Vector3d::Zero(), v * n, Vector3d::Zero(),
                                    Vector3d::Zero(), dt));
  }
  CHECK(b.F_n == Approx(-law.k_n * v * 1000 * dt).epsilon(1e-10));
  CHECK(b.F_n > 100.0 * law.sigma_c * b.area);
  const BondStress s = bond_stress(b, law);
  CHECK(s.sigma == Approx(-b.F_n / b.area).epsilon(1e-12));
  CHECK(s.sigma < 0.0);
  CHECK(s.mode == BreakMode::none);
}

TEST_CASE("pure shear: F_s = -k_s slip, shear-lever torques, shear break at tau_c") {
  const BondLaw law = series1_law();
  const Vector3d n = oblique_normal();
  const Vector3d t = perpendicular_to(n);
  BondState b = create_bond(0, 1, r_small, r_large, n, 0.0, law);
  const double dt = 1e-4;
  const double v = 1e-6;  // 0.1 nm per step; break slip 0.097 µm ≈ 970 steps
  const double slip_break = law.tau_c * b.area / law.k_s;
  REQUIRE(slip_break == Approx(0.097e-6).epsilon(3e-3));  // physics-audit.md §C

  double slip = 0.0;
  double tau_previous = 0.0;
  BondStress s;
  int steps = 0;
  for (;;) {
    // j translates along t; both spheres are rigidly attached to the contact point from their side.
    const BondKinematics kin = pair_kinematics(n, r_small, r_large, Vector3d::Zero(), v * t,
                                               Vector3d::Zero(), Vector3d::Zero(), dt);
    const BondLoad load = step_bond(b, law, kin);
    slip += v * dt;
    ++steps;
    REQUIRE((b.F_s + law.k_s * slip * t).norm() <= 1e-10 * law.k_s * slip);
    REQUIRE(b.F_n == Approx(0.0).margin(1e-20));
    // torque of the shear force at the contact point about each centre:
    //   on j: (−r_j n) × F_s ;  on i: (r_i n) × (−F_s) — same sense, the pair "rolls" together
    const Vector3d Tj = (-r_large * n).cross(b.F_s);
    const Vector3d Ti = (r_small * n).cross(-b.F_s);
    REQUIRE((load.torque_j - Tj).norm() <= 1e-12 * Tj.norm());
    REQUIRE((load.torque_i - Ti).norm() <= 1e-12 * Ti.norm());
    REQUIRE(load.torque_i.dot(load.torque_j) > 0.0);
    s = bond_stress(b, law);
    REQUIRE(s.tau == Approx(law.k_s * slip / b.area).epsilon(1e-9));
    REQUIRE(s.sigma == Approx(0.0).margin(1e-6));
    if (s.mode != BreakMode::none) break;
    tau_previous = s.tau;
    REQUIRE(steps < 5000);
  }
  CHECK(s.mode == BreakMode::shear);
  CHECK(tau_previous < law.tau_c);
  CHECK(s.tau - law.tau_c < law.k_s * v * dt / b.area);
  CHECK(s.tau_ratio >= 1.0);
  CHECK(slip - slip_break < v * dt);
  mark_broken(b, s.mode, steps * dt);
  CHECK(b.break_mode == BreakMode::shear);
  CHECK(to_string(b.break_mode) == "shear");
}

TEST_CASE(
    "bending by pure relative rotation: M_s = -k_n R^2/4 theta, tensile break from the moment "
    "term") {
  const BondLaw law = series1_law();
  const Vector3d n = oblique_normal();
  const Vector3d e = perpendicular_to(n);
  BondState b = create_bond(0, 1, r_small, r_small, n, 0.0, law);
  const double K_b = bending_stiffness(b, law);
  // σ = |M_s| R̄/I = K_b θ R̄/I = σ_c  →  θ_c = σ_c π R̄ / k_n (1.3e-3 rad, physics-audit.md §C)
  const double theta_break = law.sigma_c * b.I / (K_b * b.radius);
  REQUIRE(theta_break == Approx(law.sigma_c * pi * b.radius / law.k_n).epsilon(1e-12));
  REQUIRE(theta_break == Approx(1.3e-3).epsilon(0.04));  // the audit prints two figures
  const double dt = 1e-4;
  const double Omega = 1e-2;  // rad/s each, opposite: relative rate 2Ω, 2e-6 rad per step
  double theta = 0.0;
  BondStress s;
  int steps = 0;
  for (;;) {
    const BondKinematics kin = pair_kinematics(n, r_small, r_small, Vector3d::Zero(),
                                               Vector3d::Zero(), -Omega * e, Omega * e, dt);
    // counter-rotation of equal spheres leaves the contact point at rest: pure bending
    REQUIRE(kin.v_rel.norm() <= 1e-20);
    const BondLoad load = step_bond(b, law, kin);
    theta += 2.0 * Omega * dt;
    ++steps;
    REQUIRE((b.M_s + K_b * theta * e).norm() <= 1e-10 * K_b * theta);
    REQUIRE((load.torque_j - b.M_s).norm() <= 1e-12 * b.M_s.norm());
    REQUIRE((load.torque_i + b.M_s).norm() <= 1e-12 * b.M_s.norm());
    REQUIRE(load.force_j.norm() <= 1e-18);
    s = bond_stress(b, law);
    REQUIRE(s.sigma == Approx(K_b * theta * b.radius / b.I).epsilon(1e-9));
    REQUIRE(s.tau == Approx(0.0).margin(1e-9));
    if (s.mode != BreakMode::none) break;
    REQUIRE(steps < 5000);
  }
  CHECK(s.mode == BreakMode::tensile);
  CHECK(theta - theta_break < 2.0 * Omega * dt);
  CHECK(theta >= theta_break * (1.0 - 1e-12));
}

TEST_CASE("twisting about n: M_n = -k_s R^2/2 theta, shear break from the twisting term") {
  const BondLaw law = series1_law();
  const Vector3d n = oblique_normal();
  BondState b = create_bond(0, 1, r_small, r_small, n, 0.0, law);
  const double K_t = twisting_stiffness(b, law);
  // τ = |M_n| R̄/J = k_s θ/(π R̄) = τ_c  →  θ_c = τ_c π R̄ / k_s
  const double theta_break = law.tau_c * pi * b.radius / law.k_s;
  REQUIRE(theta_break == Approx(law.tau_c * b.J / (K_t * b.radius)).epsilon(1e-12));
  const double dt = 1e-4;
  const double Omega = 1e-3;  // j spins about n, i at rest: 1e-7 rad per step
  double theta = 0.0;
  BondStress s;
  int steps = 0;
  for (;;) {
    const BondKinematics kin = pair_kinematics(n, r_small, r_small, Vector3d::Zero(),
                                               Vector3d::Zero(), Vector3d::Zero(), Omega * n, dt);
    REQUIRE(kin.v_rel.norm() <= 1e-20);
    const BondLoad load = step_bond(b, law, kin);
    theta += Omega * dt;
    ++steps;
    REQUIRE(b.M_n == Approx(-K_t * theta).epsilon(1e-10));
    REQUIRE((load.torque_j - b.M_n * n).norm() <= 1e-12 * std::abs(b.M_n));
    REQUIRE((load.torque_i + b.M_n * n).norm() <= 1e-12 * std::abs(b.M_n));
    s = bond_stress(b, law);
    REQUIRE(s.tau == Approx(std::abs(b.M_n) * b.radius / b.J).epsilon(1e-12));
    REQUIRE(s.tau == Approx(law.k_s * theta / (pi * b.radius)).epsilon(1e-9));
    REQUIRE(s.sigma == Approx(0.0).margin(1e-9));
    if (s.mode != BreakMode::none) break;
    REQUIRE(steps < 5000);
  }
  CHECK(s.mode == BreakMode::shear);
  CHECK(theta - theta_break < Omega * dt);
  CHECK(theta >= theta_break * (1.0 - 1e-12));
}

TEST_CASE("break criteria add the force and moment terms, both criteria can fire together") {
  const BondLaw law = series1_law();
  const Vector3d n = oblique_normal();
  const Vector3d e = perpendicular_to(n);
  BondState b = create_bond(0, 1, r_small, r_small, n, 0.0, law);
  // half of σ_c from tension, 0.51 from bending: breaks; each alone would not
  b.F_n = -0.5 * law.sigma_c * b.area;
  b.M_s = 0.51 * law.sigma_c * b.I / b.radius * e;
  BondStress s = bond_stress(b, law);
  CHECK(s.sigma_ratio == Approx(1.01).epsilon(1e-12));
  CHECK(s.mode == BreakMode::tensile);
  b.M_s *= 0.9;
  CHECK(bond_stress(b, law).mode == BreakMode::none);
  // shear: force term + twisting term
  b.F_s = 0.5 * law.tau_c * b.area * e.cross(n);
  b.M_n = -0.6 * law.tau_c * b.J / b.radius;
  s = bond_stress(b, law);
  CHECK(s.tau_ratio == Approx(1.1).epsilon(1e-12));
  CHECK(s.mode == BreakMode::shear);
  b.M_s = 2.0 * law.sigma_c * b.I / b.radius * e;
  s = bond_stress(b, law);
  CHECK(s.mode == BreakMode::tensile_and_shear);
  CHECK(to_string(s.mode) == "tensile_and_shear");
  // an unbreakable law (+inf strengths) never reports a break
  BondLaw strong = law;
  strong.sigma_c = std::numeric_limits<double>::infinity();
  strong.tau_c = std::numeric_limits<double>::infinity();
  CHECK(bond_stress(b, strong).mode == BreakMode::none);
  CHECK(bond_stress(b, strong).sigma_ratio == 0.0);
}

TEST_CASE("bond loads are an action-reaction pair: total force and angular momentum balance") {
  const BondLaw law = series1_law();
  const Vector3d n = Vector3d(0.3, -0.8, 0.52).normalized();
  const double r_i = r_large;
  const double r_j = r_small;
  const double overlap = 0.1e-3;  // δ > 0 here; arms r − δ/2 sum to the centre distance
  const Vector3d x_i(0.01, -0.02, 0.005);
  const Vector3d x_j = x_i + (r_i + r_j - overlap) * n;
  BondState b = create_bond(0, 1, r_i, r_j, n, 0.0, law);
  BondKinematics kin;
  kin.n = n;
  kin.arm_i = r_i - 0.5 * overlap;
  kin.arm_j = r_j - 0.5 * overlap;
  kin.omega_i = Vector3d(0.3, 0.1, -0.2);
  kin.omega_j = Vector3d(-0.1, 0.4, 0.25);
  kin.v_rel = contact_point_velocity(Vector3d(1e-4, 0, 2e-5), Vector3d(-3e-5, 6e-5, 1e-5),
                                     kin.omega_i, kin.omega_j, n, kin.arm_i, kin.arm_j);
  kin.dt = 1e-3;
  for (int k = 0; k < 3; ++k) (void)step_bond(b, law, kin);
  const BondLoad load = step_bond(b, law, kin);
  REQUIRE(b.F_s.norm() > 0.0);
  REQUIRE(b.M_s.norm() > 0.0);
  REQUIRE(b.M_n != 0.0);
  REQUIRE(std::abs(b.F_s.dot(n)) <= 1e-15 * b.F_s.norm());
  REQUIRE(std::abs(b.M_s.dot(n)) <= 1e-15 * b.M_s.norm());
  const Vector3d F_i = -load.force_j;
  const Vector3d L_rate = x_i.cross(F_i) + x_j.cross(load.force_j) + load.torque_i + load.torque_j;
  const double scale = (x_j - x_i).norm() * load.force_j.norm() + load.torque_j.norm();
  CHECK(L_rate.norm() <= 1e-13 * scale);
}

TEST_CASE("Eqs 16-17 stiffness update keeps the stored loads, rescale and reset only on request") {
  // Table 4, series 1: k_nt = k_n0 + (N_fa/N) Δk_n with Δk_n = 3966, Δk_s = 1305; N_fa/N = 0.5.
  const double k_nt = 1000.0 + 0.5 * 3966.0;
  const double k_st = 400.0 + 0.5 * 1305.0;
  const Vector3d n = oblique_normal();
  const Vector3d t = perpendicular_to(n);
  const double dt = 1e-4;
  const double s1 = 0.3e-6;  // stretch and slip before the update, below the break values
  const double u1 = 0.03e-6;
  auto load_bond = [&](BondState& b, const BondLaw& law, double stretch, double slip) {
    (void)step_bond(
        b, law,
        pair_kinematics(n, r_small, r_small, Vector3d::Zero(), (stretch * n + slip * t) / dt,
                        Vector3d::Zero(), Vector3d(0.0, 0.0, 1e-5 / dt), dt));
  };
  BondLaw law = series1_law();
  std::vector<BondState> bonds(3, create_bond(0, 1, r_small, r_small, n, 0.0, law));
  for (BondState& b : bonds) load_bond(b, law, s1, u1);
  const BondState before = bonds[0];
  REQUIRE(before.F_n == Approx(-1000.0 * s1).epsilon(1e-12));
  REQUIRE(before.M_s.norm() > 0.0);

  SECTION("keep (default): loads unchanged, later increments use the new stiffness") {
    set_bond_stiffness(law, bonds, k_nt, k_st);
    CHECK(law.k_n == k_nt);
    CHECK(law.k_s == k_st);
    CHECK(law.sigma_c == 550.0);
    for (const BondState& b : bonds) {
      CHECK(b.F_n == before.F_n);
      CHECK(b.F_s == before.F_s);
      CHECK(b.M_n == before.M_n);
      CHECK(b.M_s == before.M_s);
    }
    const double s2 = 0.1e-6;
    const double u2 = 0.01e-6;
    BondState& b = bonds[1];
    (void)step_bond(b, law,
                    pair_kinematics(n, r_small, r_small, Vector3d::Zero(), (s2 * n + u2 * t) / dt,
                                    Vector3d::Zero(), Vector3d::Zero(), dt));
    CHECK(b.F_n == Approx(-1000.0 * s1 - k_nt * s2).epsilon(1e-12));
    CHECK((b.F_s - (before.F_s - k_st * u2 * t)).norm() <= 1e-12 * b.F_s.norm());
  }
  SECTION("rescale: loads follow the stiffness as the total-form law would") {
    set_bond_stiffness(law, bonds, k_nt, k_st, StoredLoadPolicy::rescale);
    CHECK(bonds[2].F_n == Approx(-k_nt * s1).epsilon(1e-12));
    CHECK((bonds[2].F_s - before.F_s * (k_st / 400.0)).norm() <= 1e-15);
    CHECK((bonds[2].M_s - before.M_s * (k_nt / 1000.0)).norm() <= 1e-20);
    CHECK(bonds[2].M_n == Approx(before.M_n * k_st / 400.0).epsilon(1e-12));
  }
  SECTION("reset: the bond becomes stress-free in its current configuration") {
    set_bond_stiffness(law, bonds, k_nt, k_st, StoredLoadPolicy::reset);
    for (const BondState& b : bonds) {
      CHECK(b.F_n == 0.0);
      CHECK(b.F_s.norm() == 0.0);
      CHECK(b.M_n == 0.0);
      CHECK(b.M_s.norm() == 0.0);
      CHECK(b.status == BondStatus::intact);
    }
  }
  SECTION("a bad stiffness is refused and leaves law and bonds untouched") {
    CHECK_THROWS_AS(set_bond_stiffness(law, bonds, -1.0, k_st), std::invalid_argument);
    CHECK(law.k_n == 1000.0);
    CHECK(bonds[0].F_n == before.F_n);
  }
}

TEST_CASE("bond elastic energy is the sum of the four spring energies") {
  const BondLaw law = series1_law();
  const Vector3d n = oblique_normal();
  const Vector3d e = perpendicular_to(n);
  BondState b = create_bond(0, 1, r_small, r_small, n, 0.0, law);
  const double s = 0.2e-6, u = 0.05e-6, tb = 1e-4, tt = 2e-5;
  b.F_n = -law.k_n * s;
  b.F_s = -law.k_s * u * e;
  b.M_s = -bending_stiffness(b, law) * tb * n.cross(e);
  b.M_n = -twisting_stiffness(b, law) * tt;
  const double expected =
      0.5 * (law.k_n * s * s + law.k_s * u * u + bending_stiffness(b, law) * tb * tb +
             twisting_stiffness(b, law) * tt * tt);
  CHECK(bond_elastic_energy(b, law) == Approx(expected).epsilon(1e-13));
}

TEST_CASE("bad bond input is refused") {
  BondLaw law = series1_law();
  CHECK_NOTHROW(check_bond_law(law));
  auto refused = [](BondLaw l) {
    try {
      check_bond_law(l);
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  BondLaw l = law;
  l.k_n = 0.0;
  CHECK(refused(l));
  l = law;
  l.k_s = std::numeric_limits<double>::quiet_NaN();
  CHECK(refused(l));
  l = law;
  l.sigma_c = -1.0;
  CHECK(refused(l));
  l = law;
  l.tau_c = 0.0;
  CHECK(refused(l));
  l = law;
  l.radius_coefficient = 1.5;
  CHECK(refused(l));
  l = law;
  l.radius_coefficient = 0.0;
  CHECK(refused(l));
  l = law;
  l.sigma_c = std::numeric_limits<double>::infinity();  // unbreakable is allowed
  CHECK_FALSE(refused(l));
  CHECK_THROWS_AS(create_bond(3, 3, r_small, r_small, oblique_normal(), 0.0, law),
                  std::invalid_argument);
  CHECK_THROWS_AS(create_bond(0, 1, r_small, r_small, Vector3d(1, 1, 0), 0.0, law),
                  std::invalid_argument);
  CHECK_THROWS_AS(create_bond(0, 1, -r_small, r_small, oblique_normal(), 0.0, law),
                  std::invalid_argument);
  CHECK_THROWS_AS(bond_geometry(r_small, 0.0, 0.5), std::invalid_argument);
}
