// Coulomb friction and rolling against rigid-body mechanics.
#include "dem_test_support.hpp"

#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;


TEST_CASE("sliding sphere: kinetic friction decelerates at f·g, then rolls at 5/7 of v0") {
  const double r = 2.0e-3, m = mass_of(r), g = 9.81, mu = 0.4;
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams pw{2.0e4, 2.0e4, 0.5, 0.5, mu};
  const double dt = 2e-6;
  World w(gravity_config(dt, Vec3(0, 0, -g), Vec3(-0.05, -0.05, -0.01), Vec3(0.2, 0.05, 0.05)), pp, pw);
  const double v0 = 0.3;
  const double delta_eq = m * g / pw.k_n;  // start at rest on the floor, in normal equilibrium
  w.add_particle(Vec3(0, 0, r - delta_eq), r, rho_s1, Vec3(v0, 0, 0));
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const auto& P = w.particles();
  // slip phase: the contact point slides until v − ω r = 0, at t_s = 2 v0/(7 μ g)
  const double t_slip = 2.0 * v0 / (7.0 * mu * g);
  w.advance(static_cast<std::uint64_t>(0.25 * t_slip / dt));
  const double t1 = w.time_s(), v1 = P.v[0].x();
  w.advance(static_cast<std::uint64_t>(0.5 * t_slip / dt));
  const double t2 = w.time_s(), v2 = P.v[0].x();
  CHECK((v2 - v1) / (t2 - t1) == Approx(-mu * g).epsilon(2e-3));
  // after the slip phase: rolling without slipping at 5/7 v0
  w.advance(static_cast<std::uint64_t>(0.75 * t_slip / dt));
  CHECK(P.v[0].x() == Approx(5.0 / 7.0 * v0).epsilon(2e-3));
  CHECK(P.omega[0].y() * r == Approx(P.v[0].x()).epsilon(5e-3));
}

namespace {
// A sphere released on an incline of angle θ (plane through the origin, tilted about y):
// returns its acceleration along the slope, measured between two instants after the start-up.
double incline_acceleration(double theta, double mu, double& spin_ratio) {
  const double r = 2.0e-3, m = mass_of(r), g = 9.81;
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams pw{2.0e4, 2.0e4, 0.5, 0.5, mu};
  const double dt = 2e-6;
  World w(gravity_config(dt, Vec3(0, 0, -g), Vec3(-0.01, -0.02, -0.2), Vec3(0.3, 0.02, 0.02)), pp, pw);
  const Vec3 n(std::sin(theta), 0.0, std::cos(theta));       // plane normal
  const Vec3 down_slope(std::cos(theta), 0.0, -std::sin(theta));
  const double delta_eq = m * g * std::cos(theta) / pw.k_n;
  w.add_particle((r - delta_eq) * n, r, rho_s1);
  w.add_wall_set(make_plane("incline", Vec3::Zero(), n));
  w.initialize();
  const auto& P = w.particles();
  w.advance(10000);  // 20 ms: let the tangential spring load up
  const double t1 = w.time_s(), s1 = P.v[0].dot(down_slope);
  w.advance(20000);
  const double t2 = w.time_s(), s2 = P.v[0].dot(down_slope);
  spin_ratio = P.omega[0].y() * (r - delta_eq) / s2;  // 1 when rolling without slip
  return (s2 - s1) / (t2 - t1);
}
}  // namespace

TEST_CASE("sphere on an incline: rolls without slip at a = 5/7 g sinθ below the friction limit") {
  const double theta = 20.0 * pi / 180.0, g = 9.81;
  // no slip needs μ ≥ (2/7) tanθ = 0.104
  double spin = 0.0;
  const double a = incline_acceleration(theta, 0.4, spin);
  CHECK(a == Approx(5.0 / 7.0 * g * std::sin(theta)).epsilon(3e-3));
  CHECK(spin == Approx(1.0).epsilon(3e-3));
}

TEST_CASE("sphere on an incline: slips above the friction limit, a = g (sinθ − μ cosθ)") {
  const double theta = 30.0 * pi / 180.0, g = 9.81, mu = 0.1;  // (2/7) tanθ = 0.165 > μ
  double spin = 0.0;
  const double a = incline_acceleration(theta, mu, spin);
  CHECK(a == Approx(g * (std::sin(theta) - mu * std::cos(theta))).epsilon(3e-3));
  CHECK(spin < 0.9);  // the contact point slides
}
