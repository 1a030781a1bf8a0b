// Normal impacts against the linear spring–dashpot solution (physics_support.hpp):
//  * two spheres of different sizes, head on, no gravity: m* = m1 m2/(m1 + m2);
//  * a sphere on a plane wall with the wall's own parameters: m* = m.
// Measured: the restitution e from the separation speed (exact: free flight after the
// contact), the time the contact force is non-zero and the time the overlap is positive (both
// counted in whole steps, so ±1 Δt), the overlap history δ(t) while the force is on, and the
// convergence of e with Δt (the dashpot sees the half-step velocity: a first-order error in Δt).
#include <catch2/catch.hpp>

#include "dem/contact_params.hpp"
#include "physics_support.hpp"

using namespace dem_physics;
using thixodem::dem::make_plane;

namespace {

struct Measured {
  double e = 0.0;
  double t_force = 0.0;
  double t_overlap = 0.0;
  double max_delta = 0.0;       // largest overlap seen
  double delta_error = 0.0;     // max |δ − δ_analytic| while the analytic force is on, m
  double momentum_error = 0.0;  // |ΔP| / (m1 v1 + m2 v2 magnitudes)
};

constexpr double rho = 2743.0;  // series 3 particle density (paper §3.2)

// Sphere 0 (r1) at the origin moving +x at v0/2, sphere 1 (r2) at gap g, moving −x at v0/2.
Measured two_sphere_impact(const ContactParams& pp, double r1, double r2, double v0,
                           double dt, const SpringDashpotImpact& a) {
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.dt_s = dt;
  c.threads = 1;
  World w(c, pp, pp);
  const double gap = 0.02 * r1;
  w.add_particle(Vec3(0.0, 0.0, 0.0), r1, rho, Vec3(0.5 * v0, 0.0, 0.0));
  w.add_particle(Vec3(r1 + r2 + gap, 0.0, 0.0), r2, rho, Vec3(-0.5 * v0, 0.0, 0.0));
  w.initialize();
  const double t_contact = gap / v0;  // free flight until the surfaces meet (exact)
  const double m1 = mass_of(r1, rho), m2 = mass_of(r2, rho);
  const Vec3 P0 = m1 * Vec3(0.5 * v0, 0, 0) + m2 * Vec3(-0.5 * v0, 0, 0);
  Measured out;
  int force_steps = 0, overlap_steps = 0;
  const double t_end = t_contact + 2.0 * a.t_overlap + 20 * dt;
  while (w.time_s() < t_end) {
    w.step();
    const Particles& p = w.particles();
    const std::uint32_t i = w.index_of(0), j = w.index_of(1);
    const double delta = r1 + r2 - (p.x[j] - p.x[i]).norm();
    if (p.force[i].norm() > 0.0) ++force_steps;
    if (delta > 0.0) ++overlap_steps;
    out.max_delta = std::max(out.max_delta, delta);
    const double tau = w.time_s() - t_contact;
    if (tau > 0.0 && tau < a.t_force)
      out.delta_error = std::max(out.delta_error, std::abs(delta - a.delta(tau)));
    const Vec3 P = m1 * p.v[i] + m2 * p.v[j];
    out.momentum_error = std::max(out.momentum_error, (P - P0).norm() / ((m1 + m2) * 0.5 * v0));
  }
  const Particles& p = w.particles();
  out.e = (p.v[w.index_of(1)] - p.v[w.index_of(0)]).x() / v0;
  out.t_force = force_steps * dt;
  out.t_overlap = overlap_steps * dt;
  return out;
}

// Sphere falling onto the plane z = 0 at speed v0, no gravity; the wall set carries its own
// parameters, the world's particle–wall default is deliberately different.
Measured sphere_wall_impact(const ContactParams& wall, double r, double v0, double dt,
                            const SpringDashpotImpact& a) {
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.dt_s = dt;
  c.threads = 1;
  const ContactParams other{50.0, 20.0, 0.05, 0.0, 0.1};
  World w(c, other, other);
  const double gap = 0.02 * r;
  w.add_particle(Vec3(0.0, 0.0, r + gap), r, rho, Vec3(0.0, 0.0, -v0));
  auto floor = make_plane("floor", Vec3::Zero(), Vec3::UnitZ());
  floor.params = wall;
  w.add_wall_set(floor);
  w.initialize();
  const double t_contact = gap / v0;
  Measured out;
  int force_steps = 0, overlap_steps = 0;
  const double t_end = t_contact + 2.0 * a.t_overlap + 20 * dt;
  while (w.time_s() < t_end) {
    w.step();
    const Particles& p = w.particles();
    const double delta = r - p.x[0].z();
    if (p.force[0].norm() > 0.0) ++force_steps;
    if (delta > 0.0) ++overlap_steps;
    out.max_delta = std::max(out.max_delta, delta);
    const double tau = w.time_s() - t_contact;
    if (tau > 0.0 && tau < a.t_force)
      out.delta_error = std::max(out.delta_error, std::abs(delta - a.delta(tau)));
  }
  out.e = w.particles().v[0].z() / v0;
  out.t_force = force_steps * dt;
  out.t_overlap = overlap_steps * dt;
  return out;
}

}  // namespace

TEST_CASE("analytic impact formulas: the no-tension and textbook forms agree with the engine's helpers") {
  // The helpers of dem/contact_params.hpp are what docs and scenes quote; they must be the
  // solution derived independently in physics_support.hpp.
  for (double zeta : {0.0, 0.1, 0.3, 0.5, 0.7}) {
    const auto a = spring_dashpot_impact(1200.0, 1e-4, zeta, 1.0);
    CHECK(thixodem::dem::restitution_no_tension(zeta) == Approx(a.e).epsilon(1e-12));
    CHECK(thixodem::dem::contact_duration_no_tension(1200.0, 1e-4, zeta) ==
          Approx(a.t_force).epsilon(1e-12));
    CHECK(thixodem::dem::restitution_overlap_based(zeta) == Approx(a.e_textbook).epsilon(1e-12));
    CHECK(thixodem::dem::damping_for_restitution_overlap_based(a.e_textbook) ==
          Approx(zeta).margin(1e-12));
  }
  // ζ = 0: both forms are the undamped half period, e = 1
  const auto a0 = spring_dashpot_impact(1200.0, 1e-4, 0.0, 1.0);
  CHECK(a0.e == Approx(1.0).epsilon(1e-15));
  CHECK(a0.t_force == Approx(pi / a0.omega0).epsilon(1e-15));
  CHECK(a0.t_overlap == Approx(pi / a0.omega0).epsilon(1e-12));
  // the paper's C_n = 0.3: textbook e = 0.372 (audit §C); the no-tension law rebounds faster
  const auto a3 = spring_dashpot_impact(1200.0, 1e-4, 0.3, 1.0);
  CHECK(a3.e_textbook == Approx(0.3723).margin(1e-4));
  CHECK(a3.e > a3.e_textbook);
  CHECK(a3.t_force < a3.t_textbook);
}

TEST_CASE("two-sphere normal impact: restitution and contact time of the spring-dashpot with C_n 0.3") {
  // Series 1 particle springs (Table 3: k_n = 1200 N/m), C_n = 0.3 (Table 4), radii 2 and 3 mm.
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  const double r1 = 2e-3, r2 = 3e-3, v0 = 0.2;
  const double m1 = mass_of(r1, rho), m2 = mass_of(r2, rho), m_eff = m1 * m2 / (m1 + m2);
  const auto a = spring_dashpot_impact(pp.k_n, m_eff, pp.C_n, v0);
  double previous_error = 0.0;
  for (int steps_per_contact : {100, 200, 400}) {
    const double dt = a.t_force / steps_per_contact;
    const Measured m = two_sphere_impact(pp, r1, r2, v0, dt, a);
    const double e_error = std::abs(m.e - a.e);
    INFO("steps per contact " << steps_per_contact << ": e = " << m.e << " (analytic " << a.e
         << ", textbook " << a.e_textbook << "), t_force = " << m.t_force << " s (analytic "
         << a.t_force << "), t_overlap = " << m.t_overlap << " s (analytic " << a.t_overlap << ")");
    // First-order scheme for the dashpot (it sees v(n+½) = v(n+1) − ½Δt a): the effective mass
    // is m*(1 − ζω0Δt), so |Δe| = O(ζ ω0 Δt); ζ ω0 Δt = 0.8/N here. Halving Δt halves the error.
    CHECK(e_error <= pp.C_n * a.omega0 * dt);
    if (previous_error > 0.0) {
      CHECK(previous_error / e_error > 1.6);
      CHECK(previous_error / e_error < 2.6);
    }
    previous_error = e_error;
    CHECK(std::abs(m.t_force - a.t_force) <= 1.5 * dt);
    CHECK(std::abs(m.t_overlap - a.t_overlap) <= 2.0 * dt);
    // δ(t) while the force is on: the same effective-mass shift gives a phase error of about
    // ½ ζ ω0 Δt per radian of contact phase (θ_f = 2.5 rad), times the amplitude
    CHECK(m.delta_error <= 3.0 * pp.C_n * a.omega0 * dt * a.delta(0.5 * pi / a.omega_d));
    CHECK(m.momentum_error < 1e-13);
  }
  // at 400 steps per contact: e to 0.3 %, the durations to a step
  const double dt = a.t_force / 400;
  const Measured m = two_sphere_impact(pp, r1, r2, v0, dt, a);
  CHECK(m.e == Approx(a.e).epsilon(3e-3));
  // δ_max at δ' = 0, tan(ω_d t) = √(1−ζ²)/ζ; same first-order error as e
  CHECK(m.max_delta == Approx(a.delta(std::atan(std::sqrt(1 - 0.09) / 0.3) / a.omega_d))
                           .epsilon(2.0 * pp.C_n * a.omega0 * dt));
}

TEST_CASE("two-sphere elastic impact C_n 0: e = 1 and contact time pi over omega_0") {
  const ContactParams pp{1200.0, 200.0, 0.0, 0.0, 0.2};
  const double r1 = 1.5e-3, r2 = 3e-3, v0 = 0.5;
  const double m1 = mass_of(r1, rho), m2 = mass_of(r2, rho), m_eff = m1 * m2 / (m1 + m2);
  const auto a = spring_dashpot_impact(pp.k_n, m_eff, 0.0, v0);
  const double dt = a.t_force / 200;
  const Measured m = two_sphere_impact(pp, r1, r2, v0, dt, a);
  // symplectic scheme, no damping: the rebound speed is exact up to O((ω0 Δt)²)
  CHECK(m.e == Approx(1.0).margin(std::pow(a.omega0 * dt, 2)));
  CHECK(std::abs(m.t_overlap - pi / a.omega0) <= 1.5 * dt);
  CHECK(m.max_delta == Approx(v0 / a.omega0).epsilon(1e-3));  // δ_max = v0/ω0
  CHECK(m.momentum_error < 1e-13);
}

TEST_CASE("sphere-wall normal impact: restitution and contact time with the wall parameters and m_eff = m") {
  // The paper's wall springs (Table 3: 2e6 N/m) and damping (C_n = 0.3), on a 3 mm series 3
  // particle; the world default particle–wall law is different, so the set's own law must win.
  const ContactParams wall{2e6, 2e6, 0.3, 0.1, 0.4};
  const double r = 3e-3, v0 = 0.3;
  const auto a = spring_dashpot_impact(wall.k_n, mass_of(r, rho), wall.C_n, v0);
  double previous_error = 0.0;
  for (int steps_per_contact : {100, 200, 400}) {
    const double dt = a.t_force / steps_per_contact;
    const Measured m = sphere_wall_impact(wall, r, v0, dt, a);
    INFO("steps per contact " << steps_per_contact << ": e = " << m.e << " (analytic " << a.e
         << "), t_force = " << m.t_force << " (analytic " << a.t_force << "), t_overlap = "
         << m.t_overlap << " (analytic " << a.t_overlap << ")");
    const double e_error = std::abs(m.e - a.e);
    CHECK(e_error <= wall.C_n * a.omega0 * dt);
    if (previous_error > 0.0) {
      CHECK(previous_error / e_error > 1.6);
      CHECK(previous_error / e_error < 2.6);
    }
    previous_error = e_error;
    CHECK(std::abs(m.t_force - a.t_force) <= 1.5 * dt);
    CHECK(std::abs(m.t_overlap - a.t_overlap) <= 2.0 * dt);
    CHECK(m.delta_error <= 3.0 * wall.C_n * a.omega0 * dt * a.delta(0.5 * pi / a.omega_d));
  }
}

TEST_CASE("sphere-wall elastic impact C_n 0: e = 1 and contact time pi over omega_0 with m_eff = m") {
  const ContactParams wall{1e4, 1e4, 0.0, 0.0, 0.4};
  const double r = 2e-3, v0 = 0.4;
  const auto a = spring_dashpot_impact(wall.k_n, mass_of(r, rho), 0.0, v0);
  const double dt = a.t_force / 200;
  const Measured m = sphere_wall_impact(wall, r, v0, dt, a);
  CHECK(m.e == Approx(1.0).margin(std::pow(a.omega0 * dt, 2)));
  CHECK(std::abs(m.t_overlap - pi / a.omega0) <= 1.5 * dt);
  CHECK(m.max_delta == Approx(v0 / a.omega0).epsilon(1e-3));
}

TEST_CASE("oblique sphere-wall impact in gross slip: tangential impulse = f times normal impulse") {
  // Coulomb: while the contact slides, |F_t| = f F_n, so the tangential impulse is f times the
  // normal one, J_t = f m (1 + e) v_n, and it spins the sphere up by J_t · arm / I (arm between
  // r − δ_max and r). The contact slides throughout when v_t > (7/2) f (1 + e) v_n (the
  // contact-point speed v_t − (1 + 5/2) J_t/m stays > 0): here v_t = 5 v_n.
  const ContactParams wall{2e6, 2e6, 0.3, 0.1, 0.4};
  const double r = 3e-3, v_n = 0.2, v_t = 1.0;
  const double m = mass_of(r, rho), I = inertia_of(r, rho);
  const auto a = spring_dashpot_impact(wall.k_n, m, wall.C_n, v_n);
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.dt_s = a.t_force / 400;
  c.threads = 1;
  World w(c, wall, wall);
  w.add_particle(Vec3(0.0, 0.0, 1.02 * r), r, rho, Vec3(v_t, 0.0, -v_n));
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  double max_delta = 0.0;
  while (w.time_s() < 0.02 * r / v_n + 2.0 * a.t_overlap) {
    w.step();
    max_delta = std::max(max_delta, r - w.particles().x[0].z());
  }
  const Particles& p = w.particles();
  const double e = p.v[0].z() / v_n;
  const double J_t = m * (v_t - p.v[0].x());
  INFO("e = " << e << ", v_x after = " << p.v[0].x() << ", omega_y = " << p.omega[0].y());
  CHECK(e == Approx(a.e).epsilon(5e-3));  // same normal rebound as a head-on impact
  CHECK(J_t == Approx(wall.friction * m * (1.0 + e) * v_n).epsilon(1e-9));
  CHECK(p.omega[0].y() > 0.0);  // rolls forward (+x motion, friction at the bottom)
  CHECK(I * p.omega[0].y() <= J_t * r * (1.0 + 1e-12));
  CHECK(I * p.omega[0].y() >= J_t * (r - max_delta) * (1.0 - 1e-12));
  CHECK(std::abs(p.v[0].y()) < 1e-15);
  CHECK(p.v[0].x() - p.omega[0].y() * r > 0.0);  // still sliding at the end
}

TEST_CASE("oblique two-sphere impact with the soft series 3 springs: no step creates energy") {
  // 3 mm and 2 mm series 3 spheres (k_n = 35, k_s = 15 N/m, C_n = 0.3, C_s = 0.1, f = 0.2),
  // no gravity, meeting at 0.3 m/s along the line of centres and 0.3 m/s across it: the
  // dashpots dominate the soft springs, the contact slips. Every step is audited against what
  // the scheme may add (EnergyAudit); the collision as a whole must lose energy.
  const ContactParams s3{35.0, 15.0, 0.3, 0.1, 0.2};
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.threads = 1;
  World w(c, s3, s3);
  const double r1 = 3e-3, r2 = 2e-3;
  w.add_particle(Vec3(0.0, 0.0, 0.0), r1, rho, Vec3(0.15, 0.15, 0.0));
  w.add_particle(Vec3(r1 + r2 + 1e-4, 0.0, 0.0), r2, rho, Vec3(-0.15, -0.15, 0.0));
  w.initialize();
  EnergyAudit audit(w);
  const double E0 = w.energies().total();
  while (w.time_s() < 0.03) {
    w.step();
    audit.check(w);
  }
  INFO("largest one-step rise " << audit.max_rise << " J = " << audit.max_ratio
       << " of what the scheme may add (step " << audit.worst_step << ", tolerance "
       << audit.worst_tolerance << " J); energy " << E0 << " -> " << w.energies().total() << " J");
  CHECK(w.energies().total() < E0);
  CHECK(audit.max_ratio <= 1.0);
}
