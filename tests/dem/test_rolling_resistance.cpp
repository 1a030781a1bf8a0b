// Rolling resistance (dem/contact_law_rolling.hpp) against rigid-body mechanics derived by hand:
// the law alone, a sphere rolling to rest on a plane, a sphere held on an incline below the
// rolling limit and rolling above it, conservation in a closed cloud, and the time step.
#include "dem_test_support.hpp"

#include "dem/contact_law_rolling.hpp"
#include "dem/packing.hpp"
#include "dem/rng.hpp"
#include "dem/timestep.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;

namespace {
ContactParams with_rolling(ContactParams p, double mu_r) {
  p.rolling_friction = mu_r;
  return p;
}
}  // namespace

TEST_CASE("rolling law: the spring loads at k_r = 2.25 k_n mu_r^2 R*^2, caps at mu_r R* f_n, ignores twist") {
  ContactParams p = with_rolling(ContactParams{1000.0, 300.0, 0.0, 0.0, 0.5}, 0.2);
  p.rolling_damping = 0.0;  // the spring alone (the dashpot: the next case)
  const ViscousCoefficients c = viscous_coefficients(p);
  const double R = 1e-3, f_n = 0.01, dt = 1e-5;
  const double k_r = 2.25 * 1000.0 * 0.04 * R * R;
  CHECK(c.k_r_per_R2 * R * R == Approx(k_r));
  const double I_r = 1e-10;
  double mx = 0.0, my = 0.0, mz = 0.0;
  double M[3] = {9.0, 9.0, 9.0};  // garbage: a new contact starts from zero
  // relative rotation about x (rolling) and about n = z (twist, must not load the spring)
  rolling_resistance(0, 0, 1, 2.0, 0.0, 5.0, R, I_r, f_n, c, dt, false, M, mx, my, mz);
  CHECK(M[0] == Approx(-k_r * 2.0 * dt));
  CHECK(M[1] == 0.0);
  CHECK(M[2] == 0.0);
  CHECK(mx == M[0]);  // no dashpot: the moment is the spring's
  // keeps loading linearly until the plastic limit, then stays on it
  const double limit = 0.2 * R * f_n;
  const int steps_to_limit = static_cast<int>(limit / (k_r * 2.0 * dt));
  REQUIRE(steps_to_limit > 10);
  for (int k = 1; k < steps_to_limit - 1; ++k) rolling_resistance(0, 0, 1, 2.0, 0.0, 0.0, R, I_r, f_n, c, dt, true, M, mx, my, mz);
  CHECK(M[0] == Approx(-k_r * 2.0 * dt * (steps_to_limit - 1)).epsilon(1e-9));
  for (int k = 0; k < 50; ++k) rolling_resistance(0, 0, 1, 2.0, 0.0, 0.0, R, I_r, f_n, c, dt, true, M, mx, my, mz);
  CHECK(M[0] == Approx(-limit).epsilon(1e-12));
  // reversing the rotation unloads elastically (the spring, not a constant torque)
  rolling_resistance(0, 0, 1, -2.0, 0.0, 0.0, R, I_r, f_n, c, dt, true, M, mx, my, mz);
  CHECK(M[0] == Approx(-limit + k_r * 2.0 * dt).epsilon(1e-12));
  // the contact plane turns: the stored moment is rotated into it, length kept
  const double a = 1e-3;
  const double before = std::hypot(M[0], M[1], M[2]);
  rolling_resistance(std::sin(a), 0, std::cos(a), 0.0, 0.0, 0.0, R, I_r, f_n, c, dt, true, M, mx, my, mz);
  CHECK(std::hypot(M[0], M[1], M[2]) == Approx(before).epsilon(1e-12));
  CHECK(std::abs(M[0] * std::sin(a) + M[2] * std::cos(a)) < 1e-12 * before);
  // no normal force: no moment
  rolling_resistance(0, 0, 1, 2.0, 0.0, 0.0, R, I_r, 0.0, c, dt, true, M, mx, my, mz);
  CHECK(std::hypot(M[0], M[1], M[2]) == 0.0);
  CHECK(std::hypot(mx, my, mz) == 0.0);
}

TEST_CASE("rolling law: the dashpot c_r = 2 eta_r sqrt(I_r k_r) acts below the limit, not at it") {
  ContactParams p = with_rolling(ContactParams{1000.0, 300.0, 0.0, 0.0, 0.5}, 0.2);
  p.rolling_damping = 0.4;
  const ViscousCoefficients c = viscous_coefficients(p);
  const double R = 1e-3, f_n = 0.01, dt = 1e-5, I_r = rolling_inertia(1e-4, R, 2e-4, R);
  CHECK(I_r == Approx(1.4 * 1e-4 * R * R * 1.4 * 2e-4 * R * R / (1.4 * 3e-4 * R * R)));
  const double k_r = 2.25 * 1000.0 * 0.04 * R * R, c_r = 2.0 * 0.4 * std::sqrt(I_r * k_r);
  double M[3] = {0, 0, 0}, mx, my, mz;
  rolling_resistance(0, 0, 1, 0.0, 3.0, 0.0, R, I_r, f_n, c, dt, false, M, mx, my, mz);
  CHECK(M[1] == Approx(-k_r * 3.0 * dt));
  CHECK(my == Approx(M[1] - c_r * 3.0));
  // fully mobilised: the moment is the limit, the dashpot off
  for (int k = 0; k < 100000 && std::abs(M[1]) < 0.2 * R * f_n * (1 - 1e-12); ++k)
    rolling_resistance(0, 0, 1, 0.0, 3.0, 0.0, R, I_r, f_n, c, dt, true, M, mx, my, mz);
  rolling_resistance(0, 0, 1, 0.0, 3.0, 0.0, R, I_r, f_n, c, dt, true, M, mx, my, mz);
  CHECK(my == Approx(-0.2 * R * f_n).epsilon(1e-12));
}

namespace {
// A sphere rolling without slip along +x on the floor z = 0 at v0, wall rolling friction mu_r.
struct RollingRun {
  double deceleration = 0.0;  // measured in the rolling phase, m/s²
  double distance = 0.0;      // travelled when at rest, m
  double final_speed = 0.0;   // m/s
};
RollingRun roll_on_plane(double mu_r, double v0, double duration_s) {
  const double r = 2.0e-3, m = mass_of(r), g = 9.81, dt = 2e-6;
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams pw = with_rolling(ContactParams{2.0e4, 2.0e4, 0.5, 0.5, 0.5}, mu_r);
  World w(gravity_config(dt, Vec3(0, 0, -g), Vec3(-0.05, -0.05, -0.01), Vec3(0.3, 0.05, 0.05)), pp, pw);
  const double delta_eq = m * g / pw.k_n;
  const double arm = r - delta_eq;
  w.add_particle(Vec3(0, 0, arm), r, rho_s1, Vec3(v0, 0, 0), Vec3(0, v0 / arm, 0));
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const auto& P = w.particles();
  w.advance(static_cast<std::uint64_t>(0.01 / dt));  // the rolling spring reaches its limit
  const double t1 = w.time_s(), v1 = P.v[0].x();
  w.advance(static_cast<std::uint64_t>(0.03 / dt));
  const double t2 = w.time_s(), v2 = P.v[0].x();
  RollingRun out;
  out.deceleration = (v1 - v2) / (t2 - t1);
  w.advance(static_cast<std::uint64_t>((duration_s - 0.04) / dt));
  out.distance = P.x[0].x();
  out.final_speed = P.v[0].norm();
  return out;
}
}  // namespace

TEST_CASE("sphere rolling on a plane: rolling resistance decelerates it at 5/7 mu_r g and it stops at 0.7 v0^2/(mu_r g)") {
  // rolling without slip under the moment M = mu_r r m g: (m + I/r²) a = M/r, I = 2/5 m r²,
  // so a = mu_r g / 1.4; from v0 it stops after v0²/(2a) = 0.7 v0²/(mu_r g)
  const double mu_r = 0.1, v0 = 0.1, g = 9.81;
  const RollingRun run = roll_on_plane(mu_r, v0, 0.3);
  CHECK(run.deceleration == Approx(mu_r * g / 1.4).epsilon(5e-3));
  CHECK(run.distance == Approx(0.7 * v0 * v0 / (mu_r * g)).epsilon(1e-2));
  CHECK(run.final_speed < 1e-4 * v0);
  // without rolling resistance it rolls on at v0 (the paper's contact)
  const RollingRun free_run = roll_on_plane(0.0, v0, 0.05);
  CHECK(std::abs(free_run.deceleration) < 1e-3 * mu_r * g);
  CHECK(free_run.final_speed == Approx(v0).epsilon(1e-3));
}

namespace {
// A sphere released at rest on an incline of angle theta (friction 0.8, no slip): its travel
// down the slope after `duration_s`.
double incline_travel(double theta, double mu_r, double duration_s) {
  const double r = 2.0e-3, m = mass_of(r), g = 9.81, dt = 2e-6;
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams pw = with_rolling(ContactParams{2.0e4, 2.0e4, 0.5, 0.5, 0.8}, mu_r);
  World w(gravity_config(dt, Vec3(0, 0, -g), Vec3(-0.01, -0.02, -0.2), Vec3(0.3, 0.02, 0.02)), pp, pw);
  const Vec3 n(std::sin(theta), 0.0, std::cos(theta));
  const Vec3 down_slope(std::cos(theta), 0.0, -std::sin(theta));
  const double delta_eq = m * g * std::cos(theta) / pw.k_n;
  w.add_particle((r - delta_eq) * n, r, rho_s1);
  w.add_wall_set(make_plane("incline", Vec3::Zero(), n));
  w.initialize();
  const Vec3 x0 = w.particles().x[0];
  w.advance(static_cast<std::uint64_t>(duration_s / dt));
  return (w.particles().x[0] - x0).dot(down_slope);
}
}  // namespace

TEST_CASE("sphere on an incline: held below tan(theta) = mu_r, rolls above at 5/7 g (sin - mu_r cos)") {
  // at rest the moment about the contact, m g sinθ r, is held while it is below mu_r r m g cosθ
  const double mu_r = 0.2, g = 9.81, T = 0.1;
  const double held = incline_travel(std::atan(0.8 * mu_r), mu_r, T);
  CHECK(std::abs(held) < 2e-6);  // elastic: the rolling spring's deflection only (1e-3 of r)
  // above: (m + I/r²) a = m g (sinθ − mu_r cosθ)
  const double theta = std::atan(1.5 * mu_r);
  const double rolled = incline_travel(theta, mu_r, T);
  const double a = 5.0 / 7.0 * g * (std::sin(theta) - mu_r * std::cos(theta));
  CHECK(rolled == Approx(0.5 * a * T * T).epsilon(3e-2));
  // the same slope without rolling resistance: 5/7 g sinθ
  const double free_roll = incline_travel(theta, 0.0, T);
  CHECK(free_roll == Approx(0.5 * 5.0 / 7.0 * g * std::sin(theta) * T * T).epsilon(2e-2));
}

TEST_CASE("closed cloud with rolling resistance: momentum and angular momentum conserved, energy only lost") {
  const ContactParams p = with_rolling(ContactParams{1200.0, 200.0, 0.3, 0.1, 0.4}, 0.3);
  World w(quiet_config(2e-5, Vec3::Constant(-0.2), Vec3::Constant(0.2)), p, p);
  add_cloud(w, 21);
  w.initialize();
  const Vec3 p0 = total_momentum(w);
  const Vec3 L0 = staggered_angular_momentum(w);
  const double E0 = w.energies().total();  // no walls: no work
  const auto [E_end, max_rise] = advance_watching_energy(w, 30, 100);
  REQUIRE(E_end < 0.9 * E0);  // collisions happened
  double p_scale = 0.0;
  for (std::size_t i = 0; i < w.particles().size(); ++i)
    p_scale += w.particles().mass[i] * w.particles().v[i].norm();
  CHECK((total_momentum(w) - p0).norm() < 1e-13 * p_scale);
  // the rolling moments act as equal and opposite couples on the two spheres
  CHECK((staggered_angular_momentum(w) - L0).norm() < 1e-12 * std::max(L0.norm(), 1e-12));
  CHECK(max_rise <= 1e-6 * E0);
}

TEST_CASE("time step: a stiff rolling spring limits the critical step, 2/omega0 with k_r on I*") {
  Particles P;
  const double r = 1.5e-3, m = mass_of(r);
  for (int k = 0; k < 2; ++k) {
    P.x.push_back(Vec3::Zero());
    P.radius.push_back(r);
    P.mass.push_back(m);
  }
  ContactParams wall{2e4, 2e4, 0.0, 0.0, 0.5};
  const CriticalStep plain = critical_time_step(P, {{"wall 'floor'", wall, true}});
  CHECK(plain.limited_by.find(" rolling:") == std::string::npos);
  wall.rolling_friction = 1.0;  // k_r/I = 2.25 k_n R²/(0.4 m R²) = 5.6 k_n/m: stiffer than normal
  wall.rolling_damping = 0.0;
  const CriticalStep undamped = critical_time_step(P, {{"wall 'floor'", wall, true}});
  CHECK(undamped.limited_by.find(" rolling:") != std::string::npos);
  const double k_r = 2.25 * 2e4 * r * r, I = 0.4 * m * r * r;
  CHECK(undamped.dt_s == Approx(2.0 / std::sqrt(k_r / I)).epsilon(1e-12));
  // the dashpot shortens it: ratio eta_r sqrt(3.5) on I* (c_r is sized on I_r = 3.5 I)
  wall.rolling_damping = 0.3;
  const CriticalStep rolled = critical_time_step(P, {{"wall 'floor'", wall, true}});
  const double z = 0.3 * std::sqrt(3.5);
  CHECK(rolled.dt_s == Approx(2.0 / std::sqrt(k_r / I) * (std::sqrt(1 + z * z) - z)).epsilon(1e-12));
  CHECK(rolled.dt_s < plain.dt_s);
}

TEST_CASE("contact parameters: a negative or non-finite rolling friction is refused") {
  ContactParams p{1000.0, 300.0, 0.1, 0.1, 0.5};
  p.rolling_friction = -0.1;
  CHECK_THROWS_WITH(check_contact_params(p, "particle-particle contact"),
                    Catch::Contains("rolling_friction") && Catch::Contains(">= 0"));
  p.rolling_friction = std::nan("");
  CHECK_THROWS_WITH(check_contact_params(p, "particle-particle contact"), Catch::Contains("rolling_friction"));
  p.rolling_friction = 0.3;
  CHECK_NOTHROW(check_contact_params(p, "particle-particle contact"));
  p.rolling_damping = 1.0;
  CHECK_THROWS_WITH(check_contact_params(p, "particle-particle contact"),
                    Catch::Contains("rolling_damping") && Catch::Contains("[0, 1)"));
}
