// The bond network inside the engine (dem/bond_network.hpp with dem/world.hpp): tension and
// shear breaks at the strengths, the fallback to the viscous contact, the bonded oscillator,
// the bookkeeping of the pair list through breaks, deletions and renumberings.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "bond_test_support.hpp"
#include "engine_test_support.hpp"

using namespace thixodem::dem;
using engine_test::bench_contact;
using engine_test::KinematicDriver;
using engine_test::quiet_config;

namespace {

constexpr double r_i = 1.5e-3, r_j = 2.0e-3;  // m (R̄ = l·min = 0.75 mm)

// Two spheres along the oblique normal n with a gap g between their surfaces.
void add_pair(World& w, double gap, const Vec3& n) {
  const Vec3 x0(0.01, 0.01, 0.01);
  w.add_particle(x0, r_i, 2897.0);
  w.add_particle(x0 + (r_i + r_j + gap) * n, r_j, 2897.0);
}

Vec3 pair_normal(const World& w) {
  const Particles& p = w.particles();
  return (p.x[w.index_of(1)] - p.x[w.index_of(0)]).normalized();
}
double pair_distance(const World& w) {
  const Particles& p = w.particles();
  return (p.x[w.index_of(1)] - p.x[w.index_of(0)]).norm();
}

// Checks that every bond's pair is marked bonded with its slot, that the number of bonded list
// entries equals the number of bonds, and the per-particle counts and classes.
void check_bookkeeping(const World& w, const BondNetwork& net) {
  const auto bonds = net.bonds();
  for (std::size_t s = 0; s < bonds.size(); ++s) {
    REQUIRE(w.pair_state(bonds[s].i, bonds[s].j) == PairState::bonded);
    REQUIRE(w.pair_law_slot(bonds[s].i, bonds[s].j) == static_cast<std::int32_t>(s));
  }
  const PairList& l = w.pair_list();
  std::size_t bonded_entries = 0;
  for (std::size_t e = 0; e < l.entries(); ++e) bonded_entries += l.state[e] == PairState::bonded;
  REQUIRE(bonded_entries == bonds.size());
  const Particles& p = w.particles();
  std::vector<std::uint32_t> count(p.size(), 0);
  for (const BondState& b : bonds) {
    ++count[b.i];
    ++count[b.j];
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE(net.bond_count(i) == count[i]);
    if (p.clump[i] < 0)
      REQUIRE((p.class_id[i] == static_cast<std::uint8_t>(ParticleClass::flocculated)) ==
              (count[i] > 0));
  }
}

}  // namespace

TEST_CASE("engine: bonded pair under slow tension follows F = k_n stretch and breaks at sigma_c then behaves as unbonded") {
  const BondLaw law = bond_test::series1_law();
  const Vec3 n = bond_test::oblique_normal();
  World w(quiet_config(1e-5), bench_contact(), bench_contact());
  add_pair(w, 1e-8, n);  // not touching: only the bond acts in tension
  BondNetwork net(law);
  KinematicDriver drive;
  w.set_bonded_law(&net);
  w.add_extension(&drive);
  w.initialize();
  const std::vector<IdPair> pair{{0, 1}};
  REQUIRE(net.create_bonds(w, pair).created == 1);
  check_bookkeeping(w, net);

  const BondGeometry g = bond_geometry(r_i, r_j, law.radius_coefficient);
  const double s_c = law.sigma_c * g.area / law.k_n;  // stretch at σ = σ_c in pure tension
  const double du = s_c / 2000.0;                     // per step: slow tension
  const double v0 = du / w.dt_s();
  drive.drive(w, 0, -0.5 * v0 * n);
  drive.drive(w, 1, 0.5 * v0 * n);
  const double d0 = pair_distance(w);

  double worst = 0.0;
  std::uint64_t k_break = 0;
  double stretch_at_break = 0.0;
  for (std::uint64_t k = 1; k <= 2100 && k_break == 0; ++k) {
    w.step();
    const double stretch = pair_distance(w) - d0;
    if (net.size() == 0) {
      k_break = k;
      stretch_at_break = stretch;
      break;
    }
    const Vec3 F_j = w.particles().force[w.index_of(1)];
    const Vec3 F_i = w.particles().force[w.index_of(0)];
    worst = std::max(worst, (F_j + law.k_n * stretch * n).norm() / (law.k_n * s_c));
    REQUIRE((F_i + F_j).norm() <= 1e-15);
  }
  INFO("max |F - (-k_n stretch n)| / F_c = " << worst);
  CHECK(worst < 1e-9);
  REQUIRE(k_break > 0);
  // The break happens in the first step whose stretch reaches s_c (one step = 5e-4 s_c).
  const double overshoot = (stretch_at_break - s_c) / s_c;
  INFO("break at step " << k_break << ", stretch / s_c - 1 = " << overshoot);
  CHECK(overshoot >= -1e-9);
  CHECK(overshoot < du / s_c + 1e-9);
  REQUIRE(net.break_log().size() == 1);
  const BondEndRecord& rec = net.break_log()[0];
  CHECK(rec.cause == BondEnd::tensile);
  CHECK(rec.sigma_ratio >= 1.0);
  CHECK(rec.sigma_ratio < 1.0 + du / s_c + 1e-9);
  CHECK(rec.tau_ratio < 1e-6);
  CHECK(rec.t_s == Approx(static_cast<double>(k_break) * w.dt_s()).epsilon(1e-12));
  CHECK(std::min(rec.id_i, rec.id_j) == 0);
  CHECK(std::max(rec.id_i, rec.id_j) == 1);
  // fallback: dispersed pair, dispersed particles
  CHECK(w.pair_state(w.index_of(0), w.index_of(1)) == PairState::dispersed);
  CHECK(w.particles().class_id[w.index_of(0)] == static_cast<std::uint8_t>(ParticleClass::dispersed));

  // Pulled further: no force at all (no tension without the bond).
  for (int k = 0; k < 100; ++k) {
    w.step();
    CHECK(w.particles().force[w.index_of(1)].norm() == 0.0);
  }
  // Pushed together: the viscous damping contact, f_n = k_n δ + c_n v (v = approach speed).
  const double v_app = 0.01;
  drive.drive(w, 0, 0.5 * v_app * n);
  drive.drive(w, 1, -0.5 * v_app * n);
  const ContactParams c = bench_contact();
  const double m_i = w.particles().mass[w.index_of(0)], m_j = w.particles().mass[w.index_of(1)];
  const double c_n = 2.0 * c.C_n * std::sqrt(m_i * m_j / (m_i + m_j) * c.k_n);
  int touching_steps = 0;
  double worst_contact = 0.0;
  for (int k = 0; k < 600; ++k) {
    w.step();
    const double delta = r_i + r_j - pair_distance(w);
    const Vec3 F_j = w.particles().force[w.index_of(1)];
    if (delta > 0.0) {
      ++touching_steps;
      const double expected = c.k_n * delta + c_n * v_app;
      worst_contact = std::max(worst_contact, std::abs(F_j.dot(pair_normal(w)) - expected) / expected);
    } else {
      CHECK(F_j.norm() == 0.0);
    }
  }
  INFO("contact steps " << touching_steps << ", worst relative error " << worst_contact);
  CHECK(touching_steps > 100);
  CHECK(worst_contact < 1e-9);
  CHECK(net.size() == 0);
  CHECK(net.break_log().size() == 1);
}

TEST_CASE("engine: with the break log off, a tensile break is still tallied and the pair falls back, and nothing is logged") {
  const BondLaw law = bond_test::series1_law();
  const Vec3 n = bond_test::oblique_normal();
  World w(quiet_config(1e-5), bench_contact(), bench_contact());
  add_pair(w, 1e-8, n);
  BondNetwork net(law);
  net.set_break_log(false);
  CHECK_FALSE(net.keeps_break_log());
  KinematicDriver drive;
  w.set_bonded_law(&net);
  w.add_extension(&drive);
  w.initialize();
  const std::vector<IdPair> pair{{0, 1}};
  REQUIRE(net.create_bonds(w, pair).created == 1);
  const BondGeometry g = bond_geometry(r_i, r_j, law.radius_coefficient);
  const double s_c = law.sigma_c * g.area / law.k_n;
  const double v0 = s_c / 200.0 / w.dt_s();  // breaks within about 200 steps
  drive.drive(w, 0, -0.5 * v0 * n);
  drive.drive(w, 1, 0.5 * v0 * n);
  for (int k = 0; k < 1000 && net.size() > 0; ++k) w.step();
  REQUIRE(net.size() == 0);
  CHECK(net.stress_breaks().bonds == 1);
  CHECK(net.stress_breaks().dispersed_ids.size() == 2);
  CHECK(w.pair_state(w.index_of(0), w.index_of(1)) == PairState::dispersed);
  CHECK(w.particles().class_id[w.index_of(1)] == static_cast<std::uint8_t>(ParticleClass::dispersed));
  CHECK(net.break_log().empty());
  check_bookkeeping(w, net);
}

TEST_CASE("engine: bonded pair in pure shear follows F_s = k_s slip and breaks at tau_c") {
  const BondLaw law = bond_test::series1_law();
  const Vec3 n = bond_test::oblique_normal();
  const Vec3 t = bond_test::perpendicular_to(n);
  World w(quiet_config(1e-5), bench_contact(), bench_contact());
  add_pair(w, 1e-8, n);
  BondNetwork net(law);
  KinematicDriver drive;
  w.set_bonded_law(&net);
  w.add_extension(&drive);
  w.initialize();
  const std::vector<IdPair> pair{{1, 0}};  // given in the other order: n then points 1 → 0
  REQUIRE(net.create_bonds(w, pair).created == 1);
  REQUIRE(net.bonds()[0].i == w.index_of(1));

  const BondGeometry g = bond_geometry(r_i, r_j, law.radius_coefficient);
  const double u_c = law.tau_c * g.area / law.k_s;  // slip at τ = τ_c
  const double du = u_c / 1000.0;
  const Vec3 x_j0 = w.particles().x[w.index_of(1)];
  drive.drive(w, 0, Vec3::Zero());
  drive.drive(w, 1, (du / w.dt_s()) * t);

  double worst_force = 0.0, worst_torque = 0.0;
  double slip_at_break = 0.0;
  for (int k = 1; k <= 1100; ++k) {
    w.step();
    const Vec3 x_j = w.particles().x[w.index_of(1)];
    const double slip = (x_j - x_j0).dot(t);
    if (net.size() == 0) {
      slip_at_break = slip;
      break;
    }
    const Vec3 F_j = w.particles().force[w.index_of(1)];
    worst_force = std::max(worst_force, (F_j + law.k_s * slip * t).norm() / (law.k_s * u_c));
    // shear-lever torque on j about its centre: (−arm_j n) × F_s, arm_j = r_j + gap/2
    const Vec3 n_now = pair_normal(w);
    const double arm_j = r_j - 0.5 * (r_i + r_j - pair_distance(w));
    const Vec3 T_expected = (-arm_j * n_now).cross(F_j);
    worst_torque = std::max(worst_torque, (w.particles().torque[w.index_of(1)] - T_expected).norm() /
                                              (r_j * law.k_s * u_c));
  }
  INFO("force error " << worst_force << ", torque error " << worst_torque);
  // the stored F_s turns with the contact plane, which tilts by slip/d (≤ 2.8e-5 rad here)
  CHECK(worst_force < 1.2 * u_c / (r_i + r_j));
  CHECK(worst_torque < 1e-6);
  REQUIRE(net.break_log().size() == 1);
  const BondEndRecord& rec = net.break_log()[0];
  CHECK(rec.cause == BondEnd::shear);
  CHECK(rec.tau_ratio >= 1.0);
  CHECK(rec.tau_ratio < 1.0 + du / u_c + 1e-6);
  CHECK(rec.sigma_ratio < 1e-3);
  CHECK((slip_at_break - u_c) / u_c < du / u_c + 1e-6);
  CHECK(rec.id_i == 1);
  // afterwards: nothing holds the pair (gap: no contact either)
  w.step();
  CHECK(w.particles().force[w.index_of(1)].norm() == 0.0);
}

TEST_CASE("engine: bonded two-particle oscillator has the analytic normal and twisting frequencies") {
  BondLaw law = bond_test::series1_law();
  law.sigma_c = law.tau_c = std::numeric_limits<double>::infinity();  // amplitude > break stretch
  const Vec3 n = bond_test::oblique_normal();
  const double m_i = engine_test::sphere_mass(r_i), m_j = engine_test::sphere_mass(r_j);
  const double m_eff = m_i * m_j / (m_i + m_j);
  const double I_i = 0.4 * m_i * r_i * r_i, I_j = 0.4 * m_j * r_j * r_j;
  const double R = law.radius_coefficient * r_i;
  const double K_t = 0.5 * law.k_s * R * R;
  struct Mode {
    const char* name;
    double omega;
  };
  for (const Mode mode : {Mode{"normal", std::sqrt(law.k_n / m_eff)},
                          Mode{"twisting", std::sqrt(K_t * (1.0 / I_i + 1.0 / I_j))}}) {
    const bool normal = std::string(mode.name) == "normal";
    const double T = 2.0 * std::numbers::pi / mode.omega;
    const double dt = T / 200.0;
    World w(quiet_config(dt), bench_contact(), bench_contact());
    // 20 µm gap: the 1 µm oscillation never touches, the bond sits mid-gap
    const Vec3 x0(0.01, 0.01, 0.01);
    const double amp = 1e-6;  // m (normal) — or the same contact-point arc for twisting
    if (normal) {
      const double u0 = amp * mode.omega;  // relative speed
      w.add_particle(x0, r_i, 2897.0, -(m_j / (m_i + m_j)) * u0 * n);
      w.add_particle(x0 + (r_i + r_j + 2e-5) * n, r_j, 2897.0, (m_i / (m_i + m_j)) * u0 * n);
    } else {
      const double w0 = amp / r_i * mode.omega;  // relative spin, zero total angular momentum
      w.add_particle(x0, r_i, 2897.0, Vec3::Zero(), -(I_j / (I_i + I_j)) * w0 * n);
      w.add_particle(x0 + (r_i + r_j + 2e-5) * n, r_j, 2897.0, Vec3::Zero(),
                     (I_i / (I_i + I_j)) * w0 * n);
    }
    BondNetwork net(law);
    w.set_bonded_law(&net);
    w.initialize();
    const std::vector<IdPair> pair{{0, 1}};
    REQUIRE(net.create_bonds(w, pair).created == 1);
    auto relative_rate = [&]() {
      const Particles& p = w.particles();
      const std::uint32_t a = w.index_of(0), b = w.index_of(1);
      return normal ? (p.v[b] - p.v[a]).dot(n) : (p.omega[b] - p.omega[a]).dot(n);
    };
    // zero crossings of the relative rate, linearly interpolated
    std::vector<double> crossings;
    double prev = relative_rate(), t_prev = 0.0;
    for (int k = 0; k < 2100; ++k) {
      w.step();
      const double now = relative_rate();
      if ((prev > 0.0) != (now > 0.0))
        crossings.push_back(t_prev + (w.time_s() - t_prev) * prev / (prev - now));
      prev = now;
      t_prev = w.time_s();
      REQUIRE(w.pair_state(w.index_of(0), w.index_of(1)) == PairState::bonded);
    }
    REQUIRE(crossings.size() >= 20);
    const std::size_t periods = (crossings.size() - 1) / 2;
    const double T_num = (crossings[2 * periods] - crossings[0]) / static_cast<double>(periods);
    const double T_verlet = 2.0 * std::numbers::pi / ((2.0 / dt) * std::asin(mode.omega * dt / 2.0));
    INFO(mode.name << ": T_num/T - 1 = " << T_num / T - 1.0 << ", Verlet dispersion "
                   << T_verlet / T - 1.0);
    CHECK(std::abs(T_num / T - 1.0) < 1e-4);           // (ω dt)²/24 = 4.1e-5 at 200 steps/period
    CHECK(std::abs(T_num / T_verlet - 1.0) < 1e-5);    // and exactly velocity Verlet's dispersion
    CHECK(net.break_log().empty());
  }
}

TEST_CASE("engine: bond critical time step includes the contact springs in parallel") {
  const BondLaw law = bond_test::series1_law();
  const Vec3 n = bond_test::oblique_normal();
  World w(quiet_config(1e-5), bench_contact(), bench_contact());
  add_pair(w, 0.0, n);
  BondNetwork net(law);
  w.set_bonded_law(&net);
  w.initialize();
  CHECK(std::isinf(net.critical_time_step(w)));  // no bond yet: no limit
  const std::vector<IdPair> pair{{0, 1}};
  REQUIRE(net.create_bonds(w, pair).created == 1);
  // the three blocks of docs/BONDS_CLUMPS.md §1.6, with the contact's k_n = 1200, k_s = 200 N/m
  const ContactParams c = bench_contact();
  const double m_i = engine_test::sphere_mass(r_i), m_j = engine_test::sphere_mass(r_j);
  const double I_i = 0.4 * m_i * r_i * r_i, I_j = 0.4 * m_j * r_j * r_j;
  const double R = 0.5 * r_i;
  const double inv_m = 1 / m_i + 1 / m_j, inv_I = 1 / I_i + 1 / I_j;
  const double w2 = std::max({(law.k_n + c.k_n) * inv_m, 0.5 * law.k_s * R * R * inv_I,
                              (law.k_s + c.k_s) * (inv_m + r_i * r_i / I_i + r_j * r_j / I_j) +
                                  0.25 * law.k_n * R * R * inv_I});
  const double expected = 2.0 / std::sqrt(w2) * (std::sqrt(1 + c.C_n * c.C_n) - c.C_n);
  CHECK(net.critical_time_step(w) == Approx(expected).epsilon(1e-12));
  CHECK(net.time_step_ratio(w) == Approx(1e-5 / expected).epsilon(1e-12));
  // stiffening (Eqs 16-17) lowers it
  net.set_bond_stiffness(w, 4966.0, 1705.0);
  CHECK(net.critical_time_step(w) < expected);
}

TEST_CASE("engine: bond creation refuses unknown or identical or clumped or already bonded or unlisted pairs") {
  const BondLaw law = bond_test::series1_law();
  World w(quiet_config(1e-5), bench_contact(), bench_contact());
  w.add_particle(Vec3(0.010, 0.01, 0.01), 1.5e-3, 2897.0);
  w.add_particle(Vec3(0.013, 0.01, 0.01), 1.5e-3, 2897.0);  // touching 0
  w.add_particle(Vec3(0.016, 0.01, 0.01), 1.5e-3, 2897.0);  // touching 1
  w.add_particle(Vec3(0.030, 0.01, 0.01), 1.5e-3, 2897.0);  // far from all
  BondNetwork net(law);
  ClumpSystem clumps;
  w.set_bonded_law(&net);
  w.add_extension(&clumps);
  w.initialize();
  const std::vector<std::uint32_t> members{1, 2};
  clumps.merge(w, members);
  const std::vector<IdPair> pairs{{0, 1}, {1, 0}, {0, 0}, {0, 99}, {1, 2}, {0, 3}};
  const BondCreation r = net.create_bonds(w, pairs);
  CHECK(r.created == 1);
  REQUIRE(r.refused.size() == 5);
  CHECK(r.refused[0].why == BondRefusal::already_bonded);
  CHECK(r.refused[1].why == BondRefusal::same_particle);
  CHECK(r.refused[2].why == BondRefusal::unknown_particle);
  CHECK(r.refused[3].why == BondRefusal::same_clump);
  CHECK(r.refused[4].why == BondRefusal::not_listed);
  // the member stays "clumped" although bonded
  CHECK(w.particles().class_id[w.index_of(1)] == static_cast<std::uint8_t>(ParticleClass::clumped));
  CHECK(w.particles().class_id[w.index_of(0)] == static_cast<std::uint8_t>(ParticleClass::flocculated));
}

TEST_CASE("engine: deleting bonds and changing stiffness keep the pair list and the stored loads consistent") {
  World w(engine_test::pile_config(1), bench_contact(), bench_contact());
  engine_test::add_box_pile(w, 120, 7);
  BondNetwork net(bond_test::series1_law());
  w.set_bonded_law(&net);
  w.initialize();
  w.advance(10000);  // settle (0.5 s: the bed is quiet, bonds then survive their first steps)
  const std::size_t created = bond_all_touching_pairs(w, net);
  REQUIRE(created > 100);
  check_bookkeeping(w, net);
  w.advance(50);
  // stiffness change keeps every stored load (default policy)
  std::vector<double> Fn_before;
  for (const BondState& b : net.bonds()) Fn_before.push_back(b.F_n);
  net.set_bond_stiffness(w, 2000.0, 800.0);
  CHECK(net.law().k_n == 2000.0);
  for (std::size_t s = 0; s < net.size(); ++s) CHECK(net.bonds()[s].F_n == Fn_before[s]);
  CHECK_THROWS_AS(net.set_bond_stiffness(w, -1.0, 800.0), std::invalid_argument);
  CHECK(net.law().k_n == 2000.0);
  // delete every third bond (by ids), in an arbitrary order, plus a pair that has no bond
  std::vector<IdPair> doomed;
  const Particles& p = w.particles();
  for (std::size_t s = 0; s < net.size(); s += 3)
    doomed.push_back({p.id[net.bonds()[s].j], p.id[net.bonds()[s].i]});
  std::reverse(doomed.begin(), doomed.end());
  doomed.push_back({0, 0});
  const std::size_t before = net.size(), log_before = net.break_log().size();
  const BondDeletion d = net.delete_bonds(w, doomed);
  CHECK(d.deleted == doomed.size() - 1);
  CHECK(d.not_bonded == 1);
  CHECK(net.size() == before - d.deleted);
  CHECK(net.break_log().size() == log_before + d.deleted);
  CHECK(net.break_log().back().cause == BondEnd::deleted);
  for (const IdPair& q : doomed) CHECK(net.find(w, q.id_i, q.id_j) == -1);
  check_bookkeeping(w, net);
  // keep running through renumberings (every 100 steps) and rebuilds: push the pile
  w.set_wall_velocity(*w.find_wall_set("piston"), Vec3(-0.1, 0.0, 0.0));
  const std::uint64_t reorders = w.reorder_count();
  for (int k = 0; k < 4; ++k) {
    w.advance(110);
    check_bookkeeping(w, net);
  }
  CHECK(w.reorder_count() > reorders);
}

namespace {
// Every pair appears at most once in the half list (either owner), and no row names its owner.
void check_half_list(const World& w) {
  const PairList& l = w.pair_list();
  std::vector<std::pair<std::uint32_t, std::uint32_t>> seen;
  for (std::uint32_t i = 0; i + 1 < l.offset.size(); ++i)
    for (std::uint32_t e = l.offset[i]; e < l.offset[i + 1]; ++e) {
      REQUIRE(l.j[e] != i);
      REQUIRE(l.j[e] < w.particles().size());
      seen.emplace_back(std::min(i, l.j[e]), std::max(i, l.j[e]));
    }
  std::sort(seen.begin(), seen.end());
  REQUIRE(std::adjacent_find(seen.begin(), seen.end()) == seen.end());
}

// The critical step of one bonded pair (radii a, b, touching) with the contact springs in
// parallel: the three blocks of docs/BONDS_CLUMPS.md §1.6 / §7.7 and the damped-oscillator
// factor of the contact's C_n (C_s = 0 here).
double bonded_pair_critical_step(const BondLaw& law, const ContactParams& c, double a, double b) {
  const double m_i = engine_test::sphere_mass(a), m_j = engine_test::sphere_mass(b);
  const double I_i = 0.4 * m_i * a * a, I_j = 0.4 * m_j * b * b;
  const double R = law.radius_coefficient * std::min(a, b);
  const double inv_m = 1 / m_i + 1 / m_j, inv_I = 1 / I_i + 1 / I_j;
  const double w2 = std::max({(law.k_n + c.k_n) * inv_m, 0.5 * law.k_s * R * R * inv_I,
                              (law.k_s + c.k_s) * (inv_m + a * a / I_i + b * b / I_j) +
                                  0.25 * law.k_n * R * R * inv_I});
  return 2.0 / std::sqrt(w2) * (std::sqrt(1 + c.C_n * c.C_n) - c.C_n);
}
}  // namespace

TEST_CASE("engine: a bonded pair pulled beyond the neighbour list reach stays bonded and keeps pulling") {
  BondLaw law = bond_test::series1_law();
  law.sigma_c = law.tau_c = std::numeric_limits<double>::infinity();
  const Vec3 n = bond_test::oblique_normal();
  World w(quiet_config(1e-5), bench_contact(), bench_contact());
  add_pair(w, 0.0, n);
  BondNetwork net(law);
  KinematicDriver drive;
  w.set_bonded_law(&net);
  w.add_extension(&drive);
  w.initialize();
  const std::vector<IdPair> pair{{0, 1}};
  REQUIRE(net.create_bonds(w, pair).created == 1);
  drive.drive(w, 0, Vec3::Zero());
  drive.drive(w, 1, 0.5 * n);  // 5 µm per step: past the 0.5 mm skin in ~100 steps
  const double d0 = pair_distance(w);
  const std::uint64_t rebuilds0 = w.rebuild_count();
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    w.step();
    REQUIRE(net.size() == 1);
    const double stretch = pair_distance(w) - d0;
    const Vec3 F_j = w.particles().force[w.index_of(1)];
    worst = std::max(worst, (F_j + law.k_n * stretch * pair_normal(w)).norm() / (law.k_n * stretch));
  }
  INFO("max |F + k_n stretch n| / (k_n stretch) = " << worst);
  CHECK(worst < 1e-9);
  CHECK(pair_distance(w) - d0 > 2.0 * w.skin_m());
  CHECK(w.rebuild_count() >= rebuilds0 + 2);
  CHECK(w.pair_state(w.index_of(0), w.index_of(1)) == PairState::bonded);
  CHECK(net.break_log().empty());
  check_bookkeeping(w, net);
  check_half_list(w);
}

TEST_CASE("engine: slow tension far beyond the list reach keeps the bond through rebuilds and a renumbering and breaks at sigma_c") {
  // A strong bond (σ_c chosen so that the break stretch s_c = 1.6 mm is 3.2 skins): the pair
  // is carried in the list while far beyond r_i + r_j + skin. Pulled along z; particle 0
  // crosses a cell boundary below a spectator (id 2), which changes the Morton order of the
  // three particles, so the world renumbers them while the pair is beyond reach.
  BondLaw law = bond_test::series1_law();
  const BondGeometry g = bond_geometry(r_i, r_j, law.radius_coefficient);
  const double s_c = 1.6e-3;  // m
  law.sigma_c = law.k_n * s_c / g.area;
  WorldConfig cfg = quiet_config(1e-5);
  cfg.domain_min = Vec3::Zero();
  cfg.domain_max = Vec3::Constant(0.02);  // 4 x 4 x 4 cells of 5 mm (>= 2 r_max + skin)
  cfg.reorder_interval_steps = 1;
  World w(cfg, bench_contact(), bench_contact());
  const Vec3 n = Vec3::UnitZ();
  // Morton codes of the cells: (1, 0, 1) → 5 < (0, 0, 2) → 32, and (0, 0, 1) → 4 < 5
  const Vec3 x0(2.5e-3, 2.5e-3, 10.3e-3);  // cell (0, 0, 2), 0.3 mm above the z = 1 layer
  w.add_particle(x0, r_i, 2897.0);
  w.add_particle(x0 + (r_i + r_j + 1e-8) * n, r_j, 2897.0);
  w.add_particle(Vec3(7.5e-3, 2.5e-3, 7.0e-3), 1.5e-3, 2897.0);  // cell (1, 0, 1), never listed
  BondNetwork net(law);
  KinematicDriver drive;
  w.set_bonded_law(&net);
  w.add_extension(&drive);
  w.initialize();
  const std::vector<IdPair> pair{{0, 1}};
  REQUIRE(net.create_bonds(w, pair).created == 1);
  const double du = s_c / 3200.0;  // stretch per step
  const double v0 = du / w.dt_s();
  drive.drive(w, 0, -0.5 * v0 * n);
  drive.drive(w, 1, 0.5 * v0 * n);
  drive.drive(w, 2, Vec3::Zero());
  const double d0 = pair_distance(w);
  const double reach = r_i + r_j + w.skin_m();

  double worst = 0.0;
  std::uint64_t k_break = 0;
  double stretch_at_break = 0.0;
  std::uint64_t rebuilds_beyond = 0, reorders_beyond = 0;
  std::uint64_t rebuilds = w.rebuild_count(), reorders = w.reorder_count();
  for (std::uint64_t k = 1; k <= 3300; ++k) {
    w.step();
    const double stretch = pair_distance(w) - d0;
    if (w.rebuild_count() != rebuilds && pair_distance(w) > reach) {
      rebuilds_beyond += w.rebuild_count() - rebuilds;
      reorders_beyond += w.reorder_count() - reorders;
      check_half_list(w);
    }
    rebuilds = w.rebuild_count();
    reorders = w.reorder_count();
    if (net.size() == 0) {
      k_break = k;
      stretch_at_break = stretch;
      break;
    }
    check_bookkeeping(w, net);
    const Vec3 F_j = w.particles().force[w.index_of(1)];
    const Vec3 F_i = w.particles().force[w.index_of(0)];
    worst = std::max(worst, (F_j + law.k_n * stretch * n).norm() / (law.k_n * s_c));
    REQUIRE((F_i + F_j).norm() <= 1e-15 * law.k_n * s_c);
    REQUIRE(w.particles().force[w.index_of(2)].norm() == 0.0);
  }
  INFO("max |F - (-k_n stretch n)| / F_c = " << worst << "; rebuilds beyond reach "
                                              << rebuilds_beyond << ", renumberings " << reorders_beyond);
  CHECK(worst < 1e-9);
  CHECK(w.grid().nx == 4);
  CHECK(rebuilds_beyond >= 2);
  CHECK(reorders_beyond >= 1);
  REQUIRE(k_break > 0);
  // the break happens in the first step whose stretch reaches s_c (one step = du)
  const double overshoot = (stretch_at_break - s_c) / s_c;
  INFO("break at step " << k_break << ", stretch / s_c - 1 = " << overshoot);
  CHECK(overshoot >= -1e-9);
  CHECK(overshoot < du / s_c + 1e-9);
  REQUIRE(net.break_log().size() == 1);
  const BondEndRecord& rec = net.break_log()[0];
  CHECK(rec.cause == BondEnd::tensile);
  CHECK(rec.sigma_ratio >= 1.0);
  CHECK(rec.sigma_ratio < 1.0 + du / s_c + 1e-9);
  CHECK(rec.tau_ratio < 1e-12);  // pure tension along z: no shear
  CHECK(w.pair_state(w.index_of(0), w.index_of(1)) == PairState::dispersed);
  check_bookkeeping(w, net);
  // unbonded afterwards: no force, and the pair leaves the list at the next rebuild
  const std::uint64_t rebuilds_at_break = w.rebuild_count();
  for (int k = 0; k < 1100; ++k) {
    w.step();
    REQUIRE(w.particles().force[w.index_of(1)].norm() == 0.0);
  }
  CHECK(w.rebuild_count() > rebuilds_at_break);
  CHECK(w.pair_list().entries() == 0);
  CHECK(w.lost_pairs().empty());  // a dispersed pair beyond reach is simply not listed
}

TEST_CASE("engine: bonding or stiffening under a fixed time step above the new critical step is refused and an automatic step follows") {
  // Bonds 20× stiffer than the series-1 rest values: their critical step is far below the
  // contact's alone (k_n 1200 N/m).
  BondLaw law = bond_test::series1_law();
  law.k_n = 20000.0;
  law.k_s = 8000.0;
  const ContactParams c = bench_contact();
  const Vec3 n = bond_test::oblique_normal();
  const double dt_bond = bonded_pair_critical_step(law, c, r_i, r_j);
  const std::vector<IdPair> pair{{0, 1}};

  SECTION("fixed dt above the bonded critical step: create_bonds refuses, nothing changes") {
    World w(quiet_config(1.5 * dt_bond), c, c);
    add_pair(w, 0.0, n);
    BondNetwork net(law);
    w.set_bonded_law(&net);
    w.initialize();  // stable without bonds
    const TimeStepInfo before = w.time_step();
    REQUIRE(before.dt_crit_s > 1.5 * dt_bond);
    std::string what;
    try {
      net.create_bonds(w, pair);
    } catch (const SetupError& e) {
      what = e.what();
    }
    INFO(what);
    CHECK(what.find("bonding refused") != std::string::npos);
    CHECK(what.find("above the critical step") != std::string::npos);
    CHECK(net.size() == 0);
    CHECK(w.pair_state(w.index_of(0), w.index_of(1)) == PairState::dispersed);
    CHECK(w.particles().class_id[w.index_of(0)] == static_cast<std::uint8_t>(ParticleClass::dispersed));
    CHECK(net.bond_count(w.index_of(0)) == 0);
    CHECK(w.dt_s() == before.dt_s);
    CHECK(w.time_step().dt_crit_s == before.dt_crit_s);
    w.step();  // the world still runs, unbonded
    CHECK(net.size() == 0);
  }
  SECTION("fixed dt below it: bonds accepted; stiffening past the limit refused with the law kept") {
    World w(quiet_config(0.5 * dt_bond), c, c);
    add_pair(w, 0.0, n);
    BondNetwork net(law);
    w.set_bonded_law(&net);
    w.initialize();
    REQUIRE(net.create_bonds(w, pair).created == 1);
    CHECK(w.time_step().dt_crit_s == Approx(dt_bond).epsilon(1e-12));
    w.advance(10);
    const BondState b = net.bonds()[0];
    CHECK_THROWS_AS(net.set_bond_stiffness(w, 9.0 * law.k_n, 9.0 * law.k_s), SetupError);
    CHECK(net.law().k_n == law.k_n);
    CHECK(net.law().k_s == law.k_s);
    CHECK(net.bonds()[0].F_n == b.F_n);
    CHECK(w.dt_s() == 0.5 * dt_bond);
    // twice as stiff: ω grows by √2, the critical step (with the same contact) is still above
    BondLaw stiffer = law;
    stiffer.k_n *= 2.0;
    stiffer.k_s *= 2.0;
    REQUIRE(bonded_pair_critical_step(stiffer, c, r_i, r_j) > 0.5 * dt_bond);
    net.set_bond_stiffness(w, stiffer.k_n, stiffer.k_s);
    CHECK(net.law().k_n == stiffer.k_n);
    CHECK(w.time_step().dt_crit_s == Approx(bonded_pair_critical_step(stiffer, c, r_i, r_j)).epsilon(1e-12));
  }
  SECTION("automatic dt: it shrinks to safety x the bonded critical step, and again on stiffening") {
    WorldConfig cfg = quiet_config(0.0);
    cfg.dt_safety = 0.2;
    World w(cfg, c, c);
    add_pair(w, 0.0, n);
    BondNetwork net(law);
    w.set_bonded_law(&net);
    w.initialize();
    const double dt_unbonded = w.dt_s();
    REQUIRE(w.time_step().automatic);
    REQUIRE(dt_unbonded > 0.2 * dt_bond);
    REQUIRE(net.create_bonds(w, pair).created == 1);
    CHECK(w.dt_s() == Approx(0.2 * dt_bond).epsilon(1e-12));
    CHECK(w.time_step().limited_by.find("extension") != std::string::npos);
    CHECK(net.time_step_ratio(w) == Approx(0.2).epsilon(1e-12));
    BondLaw stiffer = law;
    stiffer.k_n *= 4.0;
    stiffer.k_s *= 4.0;
    CHECK(net.critical_time_step_with(w, stiffer.k_n, stiffer.k_s) ==
          Approx(bonded_pair_critical_step(stiffer, c, r_i, r_j)).epsilon(1e-12));
    net.set_bond_stiffness(w, stiffer.k_n, stiffer.k_s);
    CHECK(w.dt_s() == Approx(0.2 * bonded_pair_critical_step(stiffer, c, r_i, r_j)).epsilon(1e-12));
    w.advance(10);
    CHECK(net.size() == 1);
  }
}

// An independent evaluation of every bond for one step: in after_drift (the state the contact
// pass will see: x(n+1), v(n+1/2), omega(n+1/2)) each bond is copied and stepped by step_bond with
// its kinematics formed the plain way (contact_point_velocity), its loads summed per particle and
// its break test taken with bond_break_mode.
class BondReference final : public StepExtension {
 public:
  explicit BondReference(const BondNetwork& net) : net_(net) {}
  struct Stepped {
    std::uint32_t id_i, id_j;
    BondState state;
    BreakMode breaks;
  };
  std::vector<Stepped> bonds;
  std::vector<Vec3> force, torque;  // Σ bond loads per particle, by persistent id
  void after_drift(World& w) override {
    const Particles& p = w.particles();
    bonds.clear();
    force.assign(p.size(), Vec3::Zero());
    torque.assign(p.size(), Vec3::Zero());
    for (BondState b : net_.bonds()) {
      const Vec3 d = p.x[b.j] - p.x[b.i];
      const double dist = d.norm(), overlap = p.radius[b.i] + p.radius[b.j] - dist;
      BondKinematics k;
      k.n = d / dist;
      k.arm_i = p.radius[b.i] - 0.5 * overlap;
      k.arm_j = p.radius[b.j] - 0.5 * overlap;
      k.v_rel = contact_point_velocity(p.v[b.i], p.v[b.j], p.omega[b.i], p.omega[b.j], k.n, k.arm_i, k.arm_j);
      k.omega_i = p.omega[b.i];
      k.omega_j = p.omega[b.j];
      k.dt = w.dt_s();
      const BondLoad l = step_bond(b, net_.law(), k);
      const std::uint32_t a = p.id[b.i], c = p.id[b.j];
      force[c] += l.force_j;
      force[a] -= l.force_j;
      torque[c] += l.torque_j;
      torque[a] += l.torque_i;
      bonds.push_back({a, c, b, bond_break_mode(b, net_.law())});
    }
  }

 private:
  const BondNetwork& net_;
};

TEST_CASE("engine: bonds evaluated in the contact pass get what step_bond gives them from the pair's kinematics") {
  BondLaw law = bond_test::series1_law();
  law.tau_c = 2.0;  // some bonds break in the first step: the breaks are compared too
  for (const int threads : {1, 2}) {
    // a: the block unbonded; b: the same block, every touching pair bonded, half of them given
    // in the other order (their bond frame is then the mirror of the pass's, owner-first, one).
    // Bonds are created stress-free, so both start the step from the same state and loads.
    World a(engine_test::pile_config(threads), bench_contact(), bench_contact());
    World b(engine_test::pile_config(threads), bench_contact(), bench_contact());
    BondNetwork net(law);
    BondReference reference(net);
    for (World* w : {&a, &b}) engine_test::add_lattice_block(*w, 5, 5, 3, 1e-3, 5);
    b.set_bonded_law(&net);
    b.add_extension(&reference);
    a.initialize();
    b.initialize();
    std::vector<IdPair> pairs;
    bool flip = false;
    for (const ContactInfo& ci : b.contacts())
      if (ci.overlap > 0.0) pairs.push_back(flip ? IdPair{ci.id_j, ci.id_i} : IdPair{ci.id_i, ci.id_j}), flip = !flip;
    REQUIRE(net.create_bonds(b, pairs).created == pairs.size());
    std::size_t mirrored = 0;
    for (const BondState& s : net.bonds()) mirrored += s.i > s.j;
    REQUIRE(mirrored > 20);
    a.step();
    b.step();
    REQUIRE(reference.bonds.size() == pairs.size());
    // the bonds' new state: the same to rounding (the pass forms the pair geometry with other
    // expressions, and a build with fused multiply-adds contracts each differently)
    double f_scale = 0.0, m_scale = 0.0;
    for (const auto& r : reference.bonds) {
      f_scale = std::max({f_scale, std::abs(r.state.F_n), r.state.F_s.norm()});
      m_scale = std::max({m_scale, std::abs(r.state.M_n), r.state.M_s.norm()});
    }
    REQUIRE(f_scale > 0.0);  // (moments are still zero after one step from rest)
    double df = 0.0, dm = 0.0, dn = 0.0;
    std::size_t compared = 0, breaking = 0;
    for (const auto& r : reference.bonds) {
      const std::int64_t s = net.find(b, r.id_i, r.id_j);
      breaking += r.breaks != BreakMode::none;
      REQUIRE((s < 0) == (r.breaks != BreakMode::none));  // broken: ended at the end of the step
      if (s < 0) continue;
      const BondState& x = net.bonds()[static_cast<std::size_t>(s)];
      REQUIRE(b.particles().id[x.i] == r.id_i);  // the bond's own orientation is kept
      df = std::max({df, std::abs(x.F_n - r.state.F_n), (x.F_s - r.state.F_s).norm()});
      dm = std::max({dm, std::abs(x.M_n - r.state.M_n), (x.M_s - r.state.M_s).norm()});
      dn = std::max(dn, (x.normal - r.state.normal).norm());
      ++compared;
    }
    INFO(threads << " threads: bond force, moment, normal differences " << df / f_scale << ", "
                 << dm / m_scale << ", " << dn << " over " << compared << " bonds");
    CHECK(compared + breaking == pairs.size());
    CHECK(compared > 5);
    CHECK(df <= 1e-12 * f_scale);
    CHECK(dm <= 1e-12 * m_scale);
    CHECK(dn <= 1e-14);
    // the bonds that broke are the reference's, each logged once with its cause
    CHECK(breaking > 0);
    REQUIRE(net.break_log().size() == breaking);
    for (const BondEndRecord& e : net.break_log()) {
      const auto it = std::find_if(reference.bonds.begin(), reference.bonds.end(), [&](const auto& r) {
        return r.id_i == e.id_i && r.id_j == e.id_j;
      });
      REQUIRE(it != reference.bonds.end());
      CHECK(static_cast<int>(e.cause) == static_cast<int>(it->breaks));
      CHECK(e.sigma_ratio == Approx(bond_stress(it->state, law).sigma_ratio).epsilon(1e-12));
      CHECK(e.tau_ratio == Approx(bond_stress(it->state, law).tau_ratio).epsilon(1e-12));
      CHECK(std::abs(e.F_n - it->state.F_n) <= 1e-12 * f_scale);
      CHECK(std::abs(e.F_s - it->state.F_s.norm()) <= 1e-12 * f_scale);
    }
    // particle loads: the unbonded twin's plus the bonds' (the same sums in another order)
    double worst = 0.0, worst_t = 0.0, scale = 0.0, scale_t = 0.0;
    for (std::size_t i = 0; i < b.particles().size(); ++i) {
      const std::uint32_t id = b.particles().id[i];
      const std::size_t k = a.index_of(id);
      worst = std::max(worst, (b.particles().force[i] - a.particles().force[k] - reference.force[id]).norm());
      worst_t = std::max(worst_t, (b.particles().torque[i] - a.particles().torque[k] - reference.torque[id]).norm());
      scale = std::max(scale, b.particles().force[i].norm());
      scale_t = std::max(scale_t, b.particles().torque[i].norm());
    }
    INFO(threads << " threads: worst force difference / max force = " << worst / scale
                 << ", torque " << worst_t / scale_t);
    CHECK(worst <= 1e-13 * scale);
    CHECK(worst_t <= 1e-13 * scale_t);
    check_bookkeeping(b, net);
  }
}
