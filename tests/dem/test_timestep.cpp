// The critical time step: the formula, and that it is the engine's actual stability limit.
#include "dem_test_support.hpp"

#include "bench/support/standard_scene.hpp"
#include "dem/timestep.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace thixodem::bench;
using namespace dem_test;

TEST_CASE("critical step of the benchmark scene: lightest pair, normal mode, damping included") {
  StandardScene s;
  s.particles = 300;  // the same radius range, fewer spheres
  World w(standard_config(s, 1), s.contact, s.contact);
  populate_standard_world(w, s);
  w.initialize();
  // two lightest spheres: radii close to 1.5 mm; the exact masses come from the packing
  const auto& P = w.particles();
  std::vector<double> m(P.mass.begin(), P.mass.end());
  std::sort(m.begin(), m.end());
  const double m_eff = m[0] * m[1] / (m[0] + m[1]);
  const double w0 = std::sqrt(1200.0 / m_eff), zeta = 0.28;
  const double expected = 2.0 / w0 * (std::sqrt(1.0 + zeta * zeta) - zeta);
  CHECK(w.time_step().dt_crit_s == Approx(expected).epsilon(1e-12));
  CHECK(w.time_step().limited_by.find("particle-particle normal") != std::string::npos);
  CHECK(w.time_step().ratio == Approx(1e-4 / expected).epsilon(1e-12));
  // ≈ 1.98e-4 s for r = 1.5 mm, ρ = 2897: the benchmark's 1e-4 s runs at about half of it
  CHECK(w.time_step().dt_crit_s == Approx(1.98e-4).epsilon(0.01));
}

TEST_CASE("automatic time step = safety × critical, and a dt above critical is refused") {
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  WorldConfig c = quiet_config(0.0);
  c.dt_safety = 0.25;
  World w(c, pp, pp);
  w.add_particle(Vec3(0, 0, 0), 2e-3, rho_s1);
  w.add_particle(Vec3(0.01, 0, 0), 2e-3, rho_s1);
  w.initialize();
  CHECK(w.time_step().automatic);
  CHECK(w.dt_s() == Approx(0.25 * w.time_step().dt_crit_s).epsilon(1e-15));

  WorldConfig too_big = quiet_config(1.01 * w.time_step().dt_crit_s);
  World w2(too_big, pp, pp);
  w2.add_particle(Vec3(0, 0, 0), 2e-3, rho_s1);
  w2.add_particle(Vec3(0.01, 0, 0), 2e-3, rho_s1);
  CHECK_THROWS_WITH(w2.initialize(), Catch::Contains("above the critical step"));
}

namespace {
// Normal oscillation of a sphere resting on a floor under gravity, perturbed from equilibrium;
// returns the amplitude ratio after/before `steps` at dt = factor × dt_crit.
double oscillation_growth(double factor, int steps, double& dt_crit) {
  const double r = 2e-3, m = mass_of(r), g = 9.81;
  const ContactParams pp{1200.0, 200.0, 0.3, 0.0, 0.0};
  const ContactParams pw{2.0e4, 2.0e3, 0.2, 0.0, 0.0};  // the wall's normal mode limits Δt
  const double w0 = std::sqrt(pw.k_n / m);
  dt_crit = 2.0 / w0 * (std::sqrt(1.0 + 0.04) - 0.2);
  WorldConfig c = quiet_config(factor * dt_crit, Vec3::Constant(-0.05), Vec3::Constant(0.05));
  c.gravity = Vec3(0, 0, -g);
  c.refuse_unstable_dt = false;
  World w(c, pp, pw);
  const double z_eq = r - m * g / pw.k_n;
  const double a0 = 1e-3 * m * g / pw.k_n;  // 0.1 % of the static overlap
  w.add_particle(Vec3(0, 0, z_eq - a0), r, rho_s1);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  double amp = 0.0;
  for (int k = 0; k < steps; ++k) {
    w.step();
    if (k >= steps - 50) amp = std::max(amp, std::abs(w.particles().x[0].z() - z_eq));
  }
  return amp / a0;
}
}  // namespace

TEST_CASE("the critical step is the engine's stability limit (2/ω0)(√(1+ζ²) − ζ)") {
  double crit = 0.0;
  const double below = oscillation_growth(0.97, 400, crit);
  double crit2 = 0.0;
  const double above = oscillation_growth(1.03, 400, crit2);
  CHECK(below < 1e-2);  // damped: decays
  CHECK(above > 1e2);   // past the limit: grows geometrically
  // and the world reports the same number
  const double r = 2e-3;
  const ContactParams pw{2.0e4, 2.0e3, 0.2, 0.0, 0.0};
  World w(quiet_config(0.0), pw, pw);
  w.add_particle(Vec3(0, 0, r), r, rho_s1);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  CHECK(w.time_step().dt_crit_s == Approx(crit).epsilon(1e-12));
}

namespace {
// An extension whose springs the test stiffens: critical step and stored energy on demand.
struct StiffeningSprings : StepExtension {
  double dt_crit = std::numeric_limits<double>::infinity();
  double energy = 0.0;
  double critical_time_step(const World&) const override { return dt_crit; }
  double elastic_energy(const World&) const override { return energy; }
};
}  // namespace

TEST_CASE("recheck_time_step: an automatic dt follows stiffer extension springs, a fixed one is refused") {
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  StiffeningSprings ext;
  World w(quiet_config(0.0), pp, pp);
  w.add_particle(Vec3(0, 0, 0), 2e-3, rho_s1);
  w.add_particle(Vec3(0.01, 0, 0), 2e-3, rho_s1);
  w.add_extension(&ext);
  w.initialize();
  const double crit0 = w.time_step().dt_crit_s;
  ext.dt_crit = 0.5 * crit0;  // the bonds became 4× stiffer than the contacts
  w.recheck_time_step();
  CHECK(w.time_step().dt_crit_s == Approx(0.5 * crit0).epsilon(1e-15));
  CHECK(w.dt_s() == Approx(w.config().dt_safety * 0.5 * crit0).epsilon(1e-15));
  CHECK(w.time_step().limited_by.find("extension") != std::string::npos);

  StiffeningSprings ext2;
  World f(quiet_config(0.5 * crit0), pp, pp);  // a fixed dt at half the contacts' limit
  f.add_particle(Vec3(0, 0, 0), 2e-3, rho_s1);
  f.add_particle(Vec3(0.01, 0, 0), 2e-3, rho_s1);
  f.add_extension(&ext2);
  f.initialize();
  ext2.dt_crit = 0.4 * crit0;
  CHECK_THROWS_WITH(f.recheck_time_step(), Catch::Contains("above the critical step"));
  CHECK(f.dt_s() == Approx(0.5 * crit0).epsilon(1e-15));  // unchanged
  CHECK(f.time_step().dt_crit_s == Approx(crit0).epsilon(1e-15));
  ext2.dt_crit = 0.6 * crit0;
  f.recheck_time_step();
  CHECK(f.time_step().dt_crit_s == Approx(0.6 * crit0).epsilon(1e-15));
  CHECK_FALSE(f.time_step().automatic);
}

TEST_CASE("energies() includes the elastic energy stored by extensions") {
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  StiffeningSprings ext;
  World w(quiet_config(0.0), pp, pp);
  w.add_particle(Vec3(0, 0, 0), 2e-3, rho_s1);
  w.add_particle(Vec3(0.01, 0, 0), 2e-3, rho_s1);
  w.add_extension(&ext);
  w.initialize();
  const double before = w.energies().total();
  ext.energy = 3.5e-6;
  CHECK(w.energies().elastic_extensions == 3.5e-6);
  CHECK(w.energies().total() - before == Approx(3.5e-6).epsilon(1e-9));
}
