// Time-step selection (dem/timestep.hpp) and what it means physically.
//
// Expected critical step, computed here from first principles: a linear contact of stiffness k
// on a mass m with damping ratio ζ, integrated by velocity Verlet with the dashpot fed the
// half-step velocity, is stable for ω0 Δt < 2(√(1+ζ²) − ζ), ω0 = √(k/m) (the spectral radius of
// its amplification matrix, physics_support.hpp, reaches 1 there; for ζ = 0 this is the
// classic leapfrog limit ω0 Δt < 2). The modes of one contact:
//   normal      k_n on m* (two spheres: m1 m2/(m1+m2); a wall: m), ζ = C_n;
//   tangential  k_s on the sliding + rolling mass: the contact point of two spheres moves by
//               F_t (1/m1 + r1²/I1 + 1/m2 + r2²/I2) = 3.5 F_t / m* per unit time² (r²/I = 2.5/m),
//               so m_t = m*/3.5, and c_s = 2 C_s √(m* k_s) gives ζ_t = C_s √3.5;
// for the two lightest particles (the lightest alone for a wall) and every law. The engine
// takes the smallest as dt_crit, and dt = safety × dt_crit when dt is not given.
#include <catch2/catch.hpp>

#include <string>

#include "physics_support.hpp"

using namespace dem_physics;
using thixodem::dem::make_plane;
using thixodem::dem::SetupError;

namespace {

constexpr double rho = 2743.0;

double critical(double k, double m, double zeta) {
  return 2.0 / std::sqrt(k / m) * (std::sqrt(1.0 + zeta * zeta) - zeta);
}

double law_critical(const ContactParams& p, double m_eff) {
  return std::min(critical(p.k_n, m_eff, p.C_n), critical(p.k_s, m_eff / 3.5, p.C_s * std::sqrt(3.5)));
}

}  // namespace

TEST_CASE("critical step formula: the spectral radius of the Verlet-dashpot map reaches 1 exactly there") {
  for (double zeta : {0.0, 0.1, 0.3, 0.187, 0.6, 0.95}) {
    const double Omega_c = 2.0 * (std::sqrt(1.0 + zeta * zeta) - zeta);
    INFO("zeta = " << zeta << ", omega0 dt_crit = " << Omega_c);
    CHECK(verlet_spectral_radius(Omega_c * (1.0 - 1e-6), zeta) <= 1.0);
    CHECK(verlet_spectral_radius(Omega_c * (1.0 + 1e-6), zeta) > 1.0);
    CHECK(verlet_spectral_radius(0.5 * Omega_c, zeta) <= 1.0);
    // the engine's helper is the same bound
    CHECK(thixodem::dem::oscillator_critical_step(1e4, 1e-4, zeta) ==
          Approx(Omega_c / std::sqrt(1e4 / 1e-4)).epsilon(1e-14));
  }
  // damping lowers the limit: C_n = 0.3 gives 0.744 of the undamped 2/ω0 (audit §C)
  CHECK(critical(1.0, 1.0, 0.3) / critical(1.0, 1.0, 0.0) == Approx(0.7440).margin(1e-4));
}

TEST_CASE("automatic dt = safety times the critical step of the stiffest contact and lightest particles") {
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};  // series 1 particles
  const ContactParams pw{5000.0, 2000.0, 0.3, 0.1, 0.4};
  const ContactParams rotor{2e6, 2e6, 0.3, 0.1, 0.4};   // Table 3 wall springs
  const double radii[] = {3e-3, 1.5e-3, 2.2e-3, 1.7e-3, 2.9e-3};
  auto build = [&](World& w, bool with_rotor) {
    for (int k = 0; k < 5; ++k) w.add_particle(Vec3(0.01 * k, 0.0, 0.01), radii[k], rho);
    w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    if (with_rotor) {
      auto r = make_plane("stiff", Vec3(0.0, -0.01, 0.0), Vec3::UnitY());
      r.params = rotor;
      w.add_wall_set(r);
    }
  };
  const double m1 = mass_of(1.5e-3, rho), m2 = mass_of(1.7e-3, rho);  // the two lightest
  const double m_pair = m1 * m2 / (m1 + m2);
  SECTION("soft walls: the particle-particle contact limits") {
    WorldConfig c;
    c.dt_safety = 0.25;
    World w(c, pp, pp);
    build(w, false);
    w.initialize();
    const double expected = std::min(law_critical(pp, m_pair), law_critical(pp, m1));
    INFO("dt_crit = " << w.time_step().dt_crit_s << " s (analytic " << expected << "), limited by "
         << w.time_step().limited_by);
    CHECK(w.time_step().dt_crit_s == Approx(expected).epsilon(1e-12));
    CHECK(w.dt_s() == Approx(0.25 * expected).epsilon(1e-12));
    CHECK(w.time_step().automatic);
    CHECK(w.time_step().ratio == Approx(0.25).epsilon(1e-12));
    // pair normal mode: m* = m/2-ish is lighter than the wall's m, same law → the pair limits
    CHECK(w.time_step().limited_by.find("particle-particle") != std::string::npos);
  }
  SECTION("default and per-set wall laws: the stiffest wall limits") {
    World w(WorldConfig{}, pp, pw);
    build(w, true);
    w.initialize();
    const double expected =
        std::min({law_critical(pp, m_pair), law_critical(pw, m1), law_critical(rotor, m1)});
    INFO("dt_crit = " << w.time_step().dt_crit_s << " s (analytic " << expected << "), limited by "
         << w.time_step().limited_by);
    CHECK(w.time_step().dt_crit_s == Approx(expected).epsilon(1e-12));
    CHECK(expected == Approx(law_critical(rotor, m1)).epsilon(1e-15));
    CHECK(w.dt_s() == Approx(0.2 * expected).epsilon(1e-12));  // default safety 0.2
    CHECK(w.time_step().limited_by.find("stiff") != std::string::npos);
    CHECK(w.time_step().limited_by.find("tangential") != std::string::npos);
    // paper wall on a 1.5 mm series 3 particle: sub-microsecond steps (audit §C: 0.5–1 µs)
    CHECK(w.dt_s() > 0.3e-6);
    CHECK(w.dt_s() < 1.0e-6);
  }
  SECTION("a requested dt is used as given and reported against the critical step") {
    WorldConfig c;
    const double crit = std::min({law_critical(pp, m_pair), law_critical(pw, m1)});
    c.dt_s = 0.9 * crit;
    World w(c, pp, pw);
    build(w, false);
    w.initialize();
    CHECK(w.dt_s() == 0.9 * crit);
    CHECK_FALSE(w.time_step().automatic);
    CHECK(w.time_step().ratio == Approx(0.9).epsilon(1e-12));
  }
  SECTION("a requested dt above the critical step is refused with a clear message") {
    WorldConfig c;
    const double crit = std::min({law_critical(pp, m_pair), law_critical(pw, m1)});
    c.dt_s = 1.001 * crit;
    World w(c, pp, pw);
    build(w, false);
    try {
      w.initialize();
      FAIL("dt = 1.001 dt_crit was accepted");
    } catch (const SetupError& e) {
      const std::string msg = e.what();
      INFO(msg);
      CHECK(msg.find("critical") != std::string::npos);
      CHECK(msg.find("dt/dt_crit = 1.001") != std::string::npos);
    }
  }
}

namespace {

// One sphere (r = 2 mm) resting on the plane z = 0 at its static overlap δ_s = m g/k_n, nudged
// with velocity v0, at dt = ratio × dt_crit with the unstable-step refusal off. One contact
// only: the system is the single oscillator the critical step is derived for. Returns the
// total energy at the end minus the start (the plane does no work; +inf when the state blew up
// to NaN/Inf) and the kinetic energy of the nudge.
struct Nudge {
  double energy_change = 0.0;
  double nudge_energy = 0.0;
  std::string limited_by;
};
Nudge nudge_on_plane(const ContactParams& wall, double ratio, std::uint64_t steps, const Vec3& v0) {
  WorldConfig c;
  c.refuse_unstable_dt = false;
  c.threads = 1;
  const double r = 2e-3, m = mass_of(r, rho);
  c.dt_s = ratio * law_critical(wall, m);
  World w(c, wall, wall);
  w.add_particle(Vec3(0.0, 0.0, r - m * 9.81 / wall.k_n), r, rho, v0);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const double E0 = w.energies().total();
  Nudge n;
  n.nudge_energy = 0.5 * m * v0.squaredNorm();
  n.limited_by = w.time_step().limited_by;
  try {
    w.advance(steps);
    n.energy_change = w.energies().total() - E0;
  } catch (const thixodem::dem::SimulationError&) {
    n.energy_change = std::numeric_limits<double>::infinity();
  }
  return n;
}

}  // namespace

TEST_CASE("the critical step is the real stability limit of a single contact: normal and tangential modes") {
  // Normal mode limiting (soft shear spring), nudged along the normal by 10 µm/s (amplitude
  // 1 nm, against δ_s = 90 nm). Below the limit the oscillation decays; above, each step
  // multiplies it by 1.33 (ζ = 0.3, 1.05 dt_crit) until the contact chatters open.
  const ContactParams normal_limits{1e4, 1e3, 0.3, 0.1, 0.4};
  const Nudge below = nudge_on_plane(normal_limits, 0.98, 2000, Vec3(0, 0, -1e-5));
  const Nudge above = nudge_on_plane(normal_limits, 1.05, 2000, Vec3(0, 0, -1e-5));
  INFO("normal: below " << below.energy_change << " J, above " << above.energy_change
       << " J, nudge " << below.nudge_energy << " J; limited by " << below.limited_by);
  CHECK(below.limited_by.find("normal") != std::string::npos);
  CHECK(below.energy_change <= 0.0);
  CHECK(above.energy_change > 100.0 * above.nudge_energy);
  // Tangential mode limiting (stiff shear spring, friction too high ever to slip), nudged
  // sideways by 10 µm/s; |λ| = 1.45 per step at 1.05 dt_crit (ζ_t = 0.187).
  const ContactParams shear_limits{1e4, 1e4, 0.3, 0.1, 1e6};
  const Nudge t_below = nudge_on_plane(shear_limits, 0.98, 2000, Vec3(1e-5, 0, 0));
  const Nudge t_above = nudge_on_plane(shear_limits, 1.05, 2000, Vec3(1e-5, 0, 0));
  INFO("tangential: below " << t_below.energy_change << " J, above " << t_above.energy_change
       << " J; limited by " << t_below.limited_by);
  CHECK(t_below.limited_by.find("tangential") != std::string::npos);
  CHECK(t_below.energy_change <= 0.0);
  CHECK(t_above.energy_change > 100.0 * t_above.nudge_energy);
}

TEST_CASE("dt_crit is a one-contact bound: a particle squeezed by two contacts is unstable at 0.9 dt_crit") {
  // dt_crit is the bound of ONE contact (dem/timestep.hpp). A sphere squeezed between two
  // planes feels 2 k_n and both dashpots on its mass: ω = √2 ω0 and ζ = √2 C_n, so its own
  // limit is (2/(√2 ω0))(√(1+2C_n²) − √2 C_n) = 0.63 dt_crit for C_n = 0.3. The engine accepts
  // dt = 0.9 dt_crit (ratio < 1), and that run is unstable. The default safety 0.2 covers such
  // modes; the hard case of a settling packing at 0.9 dt_crit stays stable. This case pins the
  // limit of the single-contact bound.
  const ContactParams wall{1e4, 1e3, 0.3, 0.1, 0.4};  // normal mode limits
  const double r = 2e-3, m = mass_of(r, rho), delta0 = 5e-4 * r;
  auto run = [&](double ratio) {
    WorldConfig c;
    c.gravity = Vec3::Zero();
    c.threads = 1;
    c.dt_s = ratio * law_critical(wall, m);
    World w(c, wall, wall);
    w.add_particle(Vec3(0.0, 0.0, r - delta0), r, rho, Vec3(0.0, 0.0, 1e-5));
    w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    w.add_wall_set(make_plane("lid", Vec3(0.0, 0.0, 2.0 * (r - delta0)), -Vec3::UnitZ()));
    w.initialize();  // accepted: dt ≤ dt_crit
    const double E0 = w.energies().total();
    w.advance(2000);
    return w.energies().total() - E0;
  };
  const double nudge = 0.5 * m * 1e-10;
  const double own = critical(2.0 * wall.k_n, m, std::sqrt(2.0) * wall.C_n) / law_critical(wall, m);
  CHECK(own == Approx(0.629).margin(1e-3));
  const double stable = run(0.97 * own), unstable = run(0.9);
  INFO("own limit " << own << " dt_crit; energy change at 0.97 of it: " << stable
       << " J, at 0.9 dt_crit: " << unstable
       << " J (nudge " << nudge << " J, static elastic " << wall.k_n * delta0 * delta0 << " J)");
  CHECK(stable <= 0.0);
  CHECK(unstable > 100.0 * nudge);
}
