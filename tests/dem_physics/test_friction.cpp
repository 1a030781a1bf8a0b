// Coulomb friction and rolling on a plane wall, against rigid-body mechanics.
//
// The sphere rests on the plane z = 0 at its static overlap δ = m g_n / k_n (the engine's lever
// arm is the centre–contact distance, arm = r − δ, so every formula below uses arm; arm/r =
// 1 − 5e-6 here). With I = (2/5) m r² and q = I/(m arm²) (≈ 2/5):
//  * launched at v0 without spin: it slides with a = −f g, spins up with α = f m g arm / I,
//    and rolls from t* = v0 / (f g (1 + 1/q)) on at v = v0/(1 + q) (≈ 5/7 v0: angular momentum
//    about the contact line is conserved, whatever the tangential spring does);
//  * a sphere that cannot spin (a block) slides to rest in v0/(f g) over v0²/(2 f g);
//  * on an incline θ: rolls without slip at a = g sinθ/(1 + q) (≈ 5/7 g sinθ) when
//    tanθ < (1 + 1/q) f (≈ 7/2 f); above, it slips at a = g (sinθ − f cosθ).
// Accelerations are least-squares slopes of v(t) over a window that starts after the
// tangential spring's start-up transient (period 2π/√(3.5 k_s/m) = 0.3 ms, damped by C_s).
#include <catch2/catch.hpp>

#include "physics_support.hpp"

using namespace dem_physics;
using thixodem::dem::make_plane;

namespace {

constexpr double rho = 2743.0, r = 2e-3, g = 9.81;

// Least-squares slope of y(t).
double slope(const std::vector<double>& t, const std::vector<double>& y) {
  const double n = static_cast<double>(t.size());
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    st += t[k];
    sy += y[k];
    stt += t[k] * t[k];
    sty += t[k] * y[k];
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

struct PlaneRun {
  double a = 0.0;      // slope of v_x over the window
  double alpha = 0.0;  // slope of ω_y over the window
  double slip_end = 0.0;  // contact-point speed v_x − ω_y arm at the end
  double v_end = 0.0, omega_end = 0.0, x_end = 0.0;
  double t_roll = -1.0;   // first time the contact point stops sliding
  double arm = 0.0;
};

// One sphere on the plane z = 0 under gravity g_vec; window [t0, t1] for the slopes.
PlaneRun run_on_plane(const Vec3& g_vec, double friction, const Vec3& v0, double t0, double t1,
                      bool lock_spin) {
  const ContactParams wall{1e4, 1e4, 0.3, 0.1, friction};
  WorldConfig c;
  c.gravity = g_vec;
  c.threads = 1;
  World w(c, wall, wall);
  const double m = mass_of(r, rho);
  const double delta = m * (-g_vec.z()) / wall.k_n;  // static overlap: k_n δ = m g_n
  w.add_particle(Vec3(0.0, 0.0, r - delta), r, rho, v0);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  SpinLock lock;
  if (lock_spin) {
    lock.ids = {0};
    w.add_extension(&lock);
  }
  w.initialize();
  PlaneRun out;
  out.arm = r - delta;
  std::vector<double> t, v, om;
  while (w.time_s() < t1) {
    w.step();
    const Particles& p = w.particles();
    const double slip = p.v[0].x() - p.omega[0].y() * out.arm;
    if (out.t_roll < 0.0 && slip <= 0.0) out.t_roll = w.time_s();
    if (w.time_s() >= t0) {
      t.push_back(w.time_s());
      v.push_back(p.v[0].x());
      om.push_back(p.omega[0].y());
    }
  }
  const Particles& p = w.particles();
  out.a = slope(t, v);
  out.alpha = slope(t, om);
  out.slip_end = p.v[0].x() - p.omega[0].y() * out.arm;
  out.v_end = p.v[0].x();
  out.omega_end = p.omega[0].y();
  out.x_end = p.x[0].x();
  return out;
}

Vec3 incline_gravity(double theta) { return g * Vec3(std::sin(theta), 0.0, -std::cos(theta)); }

}  // namespace

TEST_CASE("sphere launched without spin: slides at f g then rolls at 5/7 v0") {
  const double f = 0.4, v0 = 0.1;
  const double m = mass_of(r, rho), I = inertia_of(r, rho);
  const double arm = r - m * g / 1e4;
  const double q = I / (m * arm * arm);
  const double t_roll = v0 / (f * g * (1.0 + 1.0 / q));  // = 2 v0/(7 f g) for q = 2/5
  // sliding phase
  const PlaneRun s = run_on_plane(Vec3(0, 0, -g), f, Vec3(v0, 0, 0), 0.1 * t_roll, 0.8 * t_roll, false);
  INFO("a = " << s.a << " (analytic " << -f * g << "), alpha = " << s.alpha << " (analytic "
       << f * m * g * arm / I << ")");
  CHECK(s.a == Approx(-f * g).epsilon(1e-6));
  CHECK(s.alpha == Approx(f * m * g * arm / I).epsilon(1e-6));
  // rolling from t* on, at v0/(1 + q); spring transient long gone after 4 t*
  const PlaneRun l = run_on_plane(Vec3(0, 0, -g), f, Vec3(v0, 0, 0), 3.0 * t_roll, 4.0 * t_roll, false);
  INFO("t_roll = " << l.t_roll << " (analytic " << t_roll << "), v_end = " << l.v_end
       << " (analytic " << v0 / (1.0 + q) << ", 5/7 v0 = " << 5.0 / 7.0 * v0 << ")");
  CHECK(std::abs(l.t_roll - t_roll) <= 2.0 * 2e-5);  // within a step (Δt ≈ 1.7e-5 s)
  CHECK(l.v_end == Approx(v0 / (1.0 + q)).epsilon(1e-6));
  CHECK(l.v_end == Approx(5.0 / 7.0 * v0).epsilon(1e-4));
  CHECK(std::abs(l.slip_end) < 1e-6 * v0);
  CHECK(std::abs(l.a) < 1e-6 * f * g);  // no rolling resistance in the law: constant speed
}

TEST_CASE("sliding block on a plane: deceleration f g and stopping distance v0 squared over 2 f g") {
  // A sphere whose spin is locked (SpinLock) is a point block: Coulomb deceleration until rest,
  // then static friction holds it.
  const double f = 0.4, v0 = 0.1;
  const double t_stop = v0 / (f * g);
  const PlaneRun s = run_on_plane(Vec3(0, 0, -g), f, Vec3(v0, 0, 0), 0.05 * t_stop, 0.9 * t_stop, true);
  CHECK(s.a == Approx(-f * g).epsilon(1e-6));
  const PlaneRun e = run_on_plane(Vec3(0, 0, -g), f, Vec3(v0, 0, 0), 1.5 * t_stop, 2.0 * t_stop, true);
  INFO("stopping distance " << e.x_end << " m (analytic " << v0 * v0 / (2 * f * g) << ")");
  CHECK(e.x_end == Approx(v0 * v0 / (2.0 * f * g)).epsilon(1e-3));
  CHECK(std::abs(e.v_end) < 1e-4 * v0);  // at rest, no creep
}

TEST_CASE("sphere on an incline below the friction limit rolls without slip at 5/7 g sin theta") {
  const double f = 0.4, T = 0.04;
  const double m = mass_of(r, rho), I = inertia_of(r, rho);
  // 20°: tanθ = 0.36 well below (7/2) f = 1.4; 51.6°: tanθ = 0.9 · (7/2) f (the start-up
  // transient of the spring overshoots the limit, slips briefly, then sticks)
  for (double tan_ratio : {std::tan(20.0 * pi / 180.0) / 1.4, 0.9}) {
    const double theta = std::atan(tan_ratio * 3.5 * f);
    const PlaneRun s = run_on_plane(incline_gravity(theta), f, Vec3::Zero(), 0.5 * T, T, false);
    const double arm = r - m * g * std::cos(theta) / 1e4;
    const double a = g * std::sin(theta) / (1.0 + I / (m * arm * arm));
    INFO("theta = " << theta * 180 / pi << " deg: a = " << s.a << " (analytic " << a
         << ", 5/7 g sin = " << 5.0 / 7.0 * g * std::sin(theta) << ")");
    CHECK(s.a == Approx(a).epsilon(1e-6));
    CHECK(s.a == Approx(5.0 / 7.0 * g * std::sin(theta)).epsilon(1e-4));
    CHECK(s.alpha * arm == Approx(a).epsilon(1e-6));  // rolling: α arm = a
    CHECK(std::abs(s.slip_end) < 1e-6 * s.v_end);
  }
}

TEST_CASE("sphere on an incline above the friction limit slips at g times sin theta minus f cos theta") {
  const double f = 0.4, T = 0.04;
  const double m = mass_of(r, rho), I = inertia_of(r, rho);
  // 57°: tanθ = 1.1 · (7/2) f, just above the limit; 75°: far above
  for (double tan_ratio : {1.1, std::tan(75.0 * pi / 180.0) / 1.4}) {
    const double theta = std::atan(tan_ratio * 3.5 * f);
    const PlaneRun s = run_on_plane(incline_gravity(theta), f, Vec3::Zero(), 0.25 * T, T, false);
    const double arm = r - m * g * std::cos(theta) / 1e4;
    const double a = g * (std::sin(theta) - f * std::cos(theta));
    const double alpha = f * m * g * std::cos(theta) * arm / I;
    INFO("theta = " << theta * 180 / pi << " deg: a = " << s.a << " (analytic " << a
         << ", rolling would be " << 5.0 / 7.0 * g * std::sin(theta) << ")");
    CHECK(s.a == Approx(a).epsilon(1e-6));
    CHECK(s.alpha == Approx(alpha).epsilon(1e-6));
    CHECK(s.slip_end > 0.0);
    // and it is distinguishable from rolling
    CHECK(std::abs(s.a - 5.0 / 7.0 * g * std::sin(theta)) > 1e-3 * a);
  }
}

TEST_CASE("Coulomb slip never lengthens the tangential spring: no elastic energy from nothing") {
  // A series 3 pair contact (k_n = 35, k_s = 15 N/m, C_n = 0.3, C_s = 0.1, f = 0.2) in a fast
  // oblique approach: the normal dashpot raises f_n (and the Coulomb limit f f_n) far above
  // k_n δ, and the tangential dashpot alone exceeds the limit, so the contact slips. Whatever
  // the slip rule, the spring may only be shortened by it: its length after the step must not
  // exceed the trial length |ξ_old + v_t Δt| that the tangential displacement produced, or
  // the step creates ½ k_s (|ξ_new|² − |ξ_trial|²) of elastic energy that no force paid for
  // (found in the hard case below: 2e-7 J in one step of a series 3 column).
  using thixodem::dem::viscous_coefficients;
  const ContactParams s3{35.0, 15.0, 0.3, 0.1, 0.2};
  const auto c = viscous_coefficients(s3);
  const double m_eff = 1.5e-4, dt = 7.86e-7;
  const Vec3 n = Vec3::UnitZ();
  const double delta = 5.6e-5;
  const Vec3 v_rel(0.3, 0.0, -0.26);  // approaching at 0.26 m/s, sliding at 0.3 m/s
  Vec3 xi(4.4e-5, 0.0, 0.0);          // the spring from the previous steps, along the sliding
  const Vec3 xi_trial = xi + Vec3(v_rel.x(), v_rel.y(), 0.0) * dt;
  const auto f = thixodem::dem::viscous_contact(n, delta, v_rel, std::sqrt(m_eff), c, dt, true, xi);
  const double limit = s3.friction * f.f_n;
  INFO("f_n = " << f.f_n << " N (spring part " << s3.k_n * delta << " N), |F_t| = " << f.f_t.norm()
       << " N (limit " << limit << "), |xi| " << xi_trial.norm() << " -> " << xi.norm()
       << " m, spring energy " << 0.5 * s3.k_s * xi_trial.squaredNorm() << " -> "
       << 0.5 * s3.k_s * xi.squaredNorm() << " J");
  REQUIRE(f.f_t.norm() == Approx(limit).epsilon(1e-12));  // it does slip
  CHECK(f.f_t.x() < 0.0);                                  // friction opposes the sliding
  CHECK(xi.norm() <= xi_trial.norm() * (1.0 + 1e-12));
}
