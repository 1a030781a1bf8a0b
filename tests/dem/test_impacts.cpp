// Normal impacts against the analytic solution of the linear spring-dashpot with the engine's
// no-tension rule: overlap δ(t) = (v0/ω_d) e^{−ζω0 t} sin ω_d t until the normal force
// k δ + c δ' vanishes (contact_params.hpp: restitution_no_tension, contact_duration_no_tension).
// The duration is that of the force; the spheres still overlap geometrically for a moment
// after it, while they fly apart at the rebound speed.
#include "dem_test_support.hpp"

#include "dem/contact_params.hpp"
#include "dem/timestep.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;

namespace {

struct ImpactResult {
  double restitution;
  double duration_s;
};

// Two spheres approaching head-on along x at relative speed v_rel (no gravity, no walls).
ImpactResult pair_impact(double r1, double r2, const ContactParams& p, double v_rel, double dt) {
  World w(quiet_config(dt), p, p);
  const double gap = 1e-5;
  w.add_particle(Vec3(-r1 - gap, 0, 0), r1, rho_s1, Vec3(0.5 * v_rel, 0, 0));
  w.add_particle(Vec3(r2 + gap, 0, 0), r2, rho_s1, Vec3(-0.5 * v_rel, 0, 0));
  w.initialize();
  const auto& P = w.particles();
  auto separation_speed = [&] {
    const std::size_t a = w.index_of(0), b = w.index_of(1);
    return P.v[b].x() - P.v[a].x();
  };
  // the contact lasts while the (no-tension) normal force acts: P.force is the total load
  auto touching = [&] { return P.force[0].norm() > 0.0; };
  run_until(w, 100000, touching);
  const double t0 = w.time_s();
  run_until(w, 100000, [&] { return !touching(); });
  const double t1 = w.time_s();
  // contact starts/ends somewhere inside the steps that detect it: ±dt/2 on each end
  return {separation_speed() / v_rel, t1 - t0};
}

}  // namespace

TEST_CASE("two-sphere normal impact: restitution and duration of the linear spring-dashpot") {
  const ContactParams p{1200.0, 200.0, 0.3, 0.0, 0.0};  // Table 3/4 series 1, frictionless
  const double r = 2.0e-3;
  const double m_eff = 0.5 * mass_of(r);
  const double tc = contact_duration_no_tension(p.k_n, m_eff, p.C_n);
  const double dt = tc / 400.0;
  const ImpactResult res = pair_impact(r, r, p, 0.05, dt);
  CHECK(res.restitution == Approx(restitution_no_tension(0.3)).epsilon(2e-3));
  CHECK(res.duration_s == Approx(tc).margin(1.5 * dt));
  INFO("e = " << res.restitution << " (analytic " << restitution_no_tension(0.3) << "), t_c = "
              << res.duration_s << " s (analytic " << tc << ")");
}

TEST_CASE("two-sphere impact of unequal spheres: same restitution (damping is a fraction of critical)") {
  const ContactParams p{1200.0, 200.0, 0.3, 0.0, 0.0};
  const double r1 = 1.5e-3, r2 = 3.0e-3;
  const double m1 = mass_of(r1), m2 = mass_of(r2);
  const double m_eff = m1 * m2 / (m1 + m2);
  const double tc = contact_duration_no_tension(p.k_n, m_eff, p.C_n);
  const double dt = tc / 400.0;
  const ImpactResult res = pair_impact(r1, r2, p, 0.05, dt);
  CHECK(res.restitution == Approx(restitution_no_tension(0.3)).epsilon(2e-3));
  CHECK(res.duration_s == Approx(tc).margin(1.5 * dt));
}

TEST_CASE("two-sphere impact without damping is elastic (e = 1, t_c = π√(m*/k))") {
  const ContactParams p{1200.0, 200.0, 0.0, 0.0, 0.0};
  const double r = 2.0e-3;
  const double m_eff = 0.5 * mass_of(r);
  const double tc = pi * std::sqrt(m_eff / p.k_n);
  const ImpactResult res = pair_impact(r, r, p, 0.05, tc / 400.0);
  CHECK(res.restitution == Approx(1.0).epsilon(1e-4));
  CHECK(res.duration_s == Approx(tc).margin(1.5 * tc / 400.0));
}

namespace {
// A sphere flying at v0 against wall set `wall` along −n (n = the wall normal at the contact).
ImpactResult wall_impact(WallSet wall, const Vec3& start, const Vec3& velocity, double r,
                         const ContactParams& pw, double dt) {
  const ContactParams pp{1200.0, 200.0, 0.3, 0.0, 0.0};
  World w(quiet_config(dt), pp, pw);
  w.add_particle(start, r, rho_s1, velocity);
  w.add_wall_set(std::move(wall));
  w.initialize();
  auto touching = [&] { return w.particles().force[0].norm() > 0.0; };
  run_until(w, 200000, touching);
  const double t0 = w.time_s();
  run_until(w, 200000, [&] { return !touching(); });
  const Vec3 v_after = w.particles().v[0];
  return {v_after.norm() / velocity.norm(), w.time_s() - t0};
}
}  // namespace

TEST_CASE("sphere-wall impact: wall contacts use m* = m and the wall's own law") {
  const double r = 2.0e-3, m = mass_of(r);
  const ContactParams pw{2.0e4, 1.0e4, 0.3, 0.0, 0.0};
  const double tc = contact_duration_no_tension(pw.k_n, m, pw.C_n);
  const double dt = tc / 400.0;
  const double e = restitution_no_tension(0.3);
  SECTION("plane") {
    const ImpactResult res = wall_impact(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()),
                                         Vec3(0, 0, r + 1e-5), Vec3(0, 0, -0.05), r, pw, dt);
    CHECK(res.restitution == Approx(e).epsilon(2e-3));
    CHECK(res.duration_s == Approx(tc).margin(1.5 * dt));
  }
  SECTION("inside of a cylinder (beaker wall)") {
    const ImpactResult res =
        wall_impact(make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), 0.02, -0.01, 0.01, false,
                                  false, Containment::inside),
                    Vec3(0.02 - r - 1e-5, 0, 0), Vec3(0.05, 0, 0), r, pw, dt);
    CHECK(res.restitution == Approx(e).epsilon(2e-3));
    CHECK(res.duration_s == Approx(tc).margin(1.5 * dt));
  }
  SECTION("triangle facet") {
    const std::vector<Vec3> v{{-0.01, -0.01, 0}, {0.01, -0.01, 0}, {0, 0.01, 0}};
    const ImpactResult res = wall_impact(make_facets("tri", v, {{0, 1, 2}}), Vec3(0, 0, r + 1e-5),
                                         Vec3(0, 0, -0.05), r, pw, dt);
    CHECK(res.restitution == Approx(e).epsilon(2e-3));
    CHECK(res.duration_s == Approx(tc).margin(1.5 * dt));
  }
}

TEST_CASE("a sphere hitting a shared edge of two facets gets one contact, not two") {
  // two coplanar triangles sharing the edge x = 0; a sphere landing on the edge must bounce
  // exactly like on a single plane
  const double r = 2.0e-3, m = mass_of(r);
  const ContactParams pw{2.0e4, 1.0e4, 0.0, 0.0, 0.0};
  const double tc = pi * std::sqrt(m / pw.k_n);
  const std::vector<Vec3> v{{-0.01, -0.01, 0}, {0, -0.01, 0}, {0, 0.01, 0}, {0.01, 0.01, 0}};
  const ImpactResult res = wall_impact(make_facets("two", v, {{0, 1, 2}, {1, 3, 2}}),
                                       Vec3(0, 0, r + 1e-5), Vec3(0, 0, -0.05), r, pw, tc / 400.0);
  CHECK(res.duration_s == Approx(tc).margin(1.5 * tc / 400.0));
  CHECK(res.restitution == Approx(1.0).epsilon(1e-4));
}
