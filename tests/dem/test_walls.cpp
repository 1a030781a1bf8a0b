// Wall geometry and prescribed motion: closest points, the rotor's torque, the lifting cone.
#include "dem_test_support.hpp"

#include "dem/wall_state.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;

TEST_CASE("closest point on a triangle: face, edge and vertex regions") {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  CHECK((closest_point_on_triangle(Vec3(0.2, 0.2, 1), a, b, c) - Vec3(0.2, 0.2, 0)).norm() < 1e-15);
  CHECK((closest_point_on_triangle(Vec3(0.5, -1, 0.3), a, b, c) - Vec3(0.5, 0, 0)).norm() < 1e-15);
  CHECK((closest_point_on_triangle(Vec3(2, -1, 0), a, b, c) - b).norm() < 1e-15);
  CHECK((closest_point_on_triangle(Vec3(1, 1, 0), a, b, c) - Vec3(0.5, 0.5, 0)).norm() < 1e-15);
}

TEST_CASE("profile walls: a cylinder, its caps and a cone, by closest point") {
  WallSet rotor = make_cylinder("rotor", Vec3(0.01, 0, 0), Vec3::UnitZ(), 0.01, 0.005, 0.16, true,
                                true, Containment::outside);
  REQUIRE(rotor.profile.size() == 3);
  WallSetState s;
  s.profile_origin = rotor.profile_origin;
  s.profile_axis = rotor.profile_axis;
  auto nearest = [&](const Vec3& x, Vec3& point, Vec3& normal) {
    double best = 1e9;
    for (const auto& seg : rotor.profile) {
      WallElementWorld e;
      e.kind = WallElementKind::profile_segment;
      e.segment = seg;
      Vec3 p, n;
      double d;
      wall_closest_point(e, s, x, p, n, d);
      if (d < best) {
        best = d;
        point = p;
        normal = n;
      }
    }
    return best;
  };
  Vec3 p, n;
  // beside the lateral surface (outside): distance ρ − R, normal radial
  CHECK(nearest(Vec3(0.01 + 0.013, 0, 0.05), p, n) == Approx(0.003).epsilon(1e-12));
  CHECK((n - Vec3::UnitX()).norm() < 1e-12);
  // below the bottom cap
  CHECK(nearest(Vec3(0.012, 0.003, 0.002), p, n) == Approx(0.003).epsilon(1e-12));
  CHECK((n + Vec3::UnitZ()).norm() < 1e-12);
  // beside the bottom rim: the distance to the rim circle
  const double d = nearest(Vec3(0.01 + 0.013, 0, 0.001), p, n);
  CHECK(d == Approx(std::hypot(0.003, 0.004)).epsilon(1e-12));
  // a cone: 45 mm → 20 mm radius over 75 mm (the flow cone), point on the axis plane inside
  WallSet cone = make_cone("cone", Vec3::Zero(), Vec3::UnitZ(), 0.045, 0.020, 0.0, 0.075);
  WallElementWorld e;
  e.kind = WallElementKind::profile_segment;
  e.segment = cone.profile[0];
  WallSetState cs;
  double dist;
  wall_closest_point(e, cs, Vec3(0.0, 0.02, 0.0375), p, n, dist);
  // distance from (ρ, z) = (20 mm, 37.5 mm) to the generator line ρ = 45 − z/3 mm
  const double slope = 25.0 / 75.0;
  CHECK(dist == Approx((0.045 - slope * 0.0375 - 0.02) / std::sqrt(1 + slope * slope)).epsilon(1e-12));
  CHECK(inside_profile(cone.profile, 0.02, 0.0375));
  CHECK_FALSE(inside_profile(cone.profile, 0.04, 0.0375));
}

TEST_CASE("cylinder band shortcut: straight across inside and outside and a tilted axis") {
  // the band of a cylinder of radius 10 mm about an axis through (0.01, 0.02, 0) along
  // (1, 1, 2)/sqrt(6), from z = 5 to 160 mm along it
  const Vec3 axis = Vec3(1, 1, 2).normalized();
  const Vec3 origin(0.01, 0.02, 0.0);
  WallSetState s;
  s.profile_origin = origin;
  s.profile_axis = axis;
  WallElementWorld e;
  e.kind = WallElementKind::profile_segment;
  e.segment = ProfileSegment{0.010, 0.005, 0.010, 0.160};
  const Vec3 u = axis.cross(Vec3::UnitX()).normalized(), w = axis.cross(u);
  for (const double rho : {0.004, 0.0099, 0.0101, 0.013}) {
    for (const double phi : {0.0, 1.0, 2.5, -2.0}) {
      const double z = 0.07;
      const Vec3 e_rho = std::cos(phi) * u + std::sin(phi) * w;
      const Vec3 x = origin + z * axis + rho * e_rho;
      Vec3 p = Vec3::Zero(), n = Vec3::Zero();
      double d = -1.0;
      REQUIRE(cylinder_band_closest_point(e, s, x, p, n, d));
      CHECK(d == Approx(std::abs(rho - 0.010)).epsilon(1e-10));
      CHECK((p - (origin + z * axis + 0.010 * e_rho)).norm() < 1e-15);
      CHECK((n - (rho > 0.010 ? e_rho : Vec3(-e_rho))).norm() < 1e-12);  // wall → particle
      // the general segment code (no shortcut) gives the same
      const ProfileSegment seg = e.segment;
      double rc, zc;
      closest_point_on_segment_2d(rho, z, seg, rc, zc);
      CHECK(rc == Approx(0.010).epsilon(1e-15));
      CHECK(zc == Approx(z).epsilon(1e-12));
    }
  }
  Vec3 p = Vec3::Zero(), n = Vec3::Zero();
  double d = 0.0;
  // beyond an end, on the axis, or a cone: the general code decides
  CHECK_FALSE(cylinder_band_closest_point(e, s, origin + 0.2 * axis + 0.013 * u, p, n, d));
  CHECK_FALSE(cylinder_band_closest_point(e, s, origin + 0.001 * axis + 0.013 * u, p, n, d));
  WallSetState upright;  // axis z through the origin: a point on it has ρ = 0 exactly
  CHECK_FALSE(cylinder_band_closest_point(e, upright, Vec3(0.0, 0.0, 0.07), p, n, d));
  WallElementWorld cone = e;
  cone.segment = ProfileSegment{0.045, 0.0, 0.020, 0.075};
  CHECK_FALSE(cylinder_band_closest_point(cone, s, origin + 0.03 * axis + 0.01 * u, p, n, d));
  // and wall_closest_point takes the shortcut's answer where it applies
  const Vec3 x = origin + 0.05 * axis + 0.0123 * w;
  wall_closest_point(e, s, x, p, n, d);
  CHECK(d == Approx(0.0023).epsilon(1e-10));
  CHECK((n - w).norm() < 1e-12);
}

TEST_CASE("disc rotor: 8 sides give the 32 wall elements of the viscometer rotor") {
  WallSet w = make_disc_rotor("disc", Vec3(0, 0, 0.03), Vec3::UnitZ(), 0.0175, 0.0016, 8);
  CHECK(w.triangles.size() == 32);
  // closed: the facet normals (a→b→c) all point outwards
  for (const auto& t : w.triangles) {
    const Vec3 nrm = (t.b - t.a).cross(t.c - t.a);
    const Vec3 mid = (t.a + t.b + t.c) / 3.0 - Vec3(0, 0, 0.03);
    CHECK(nrm.dot(mid) > 0.0);
  }
}

TEST_CASE("rotating cylinder dragging a particle: torque = −f^w m g ρ while it slips") {
  // A sphere resting on the top cap of a closed cylinder spinning at ω about +z. While the cap
  // slides under it, kinetic friction μ m g acts on the sphere along the surface velocity
  // (tangential, +φ) and on the cylinder the opposite way: T_z = −μ m g ρ, the sphere
  // accelerates at μ g. (The slip lasts t = (2/7) ω ρ/(μ g) = 16 ms here.)
  const double r = 2.0e-3, m = mass_of(r), g = 9.81, mu = 0.4, omega = 50.0, rho = 0.008;
  const ContactParams pp{1200.0, 200.0, 0.3, 0.0, 0.2};
  const ContactParams pw{2.0e4, 2.0e4, 0.5, 0.5, mu};
  WorldConfig c = quiet_config(2e-6, Vec3(-0.03, -0.03, -0.01), Vec3(0.03, 0.03, 0.05));
  c.gravity = Vec3(0, 0, -g);
  World w(c, pp, pw);
  const double z_top = 0.02;
  const double delta_eq = m * g / pw.k_n;
  w.add_particle(Vec3(rho, 0, z_top + r - delta_eq), r, rho_s1);
  WallSet cyl = make_cylinder("rotor", Vec3::Zero(), Vec3::UnitZ(), 0.015, 0.0, z_top, true, true,
                              Containment::outside);
  cyl.motion.omega_t_s = {0.0};
  cyl.motion.omega_rad_s = {omega};
  const std::size_t k = w.add_wall_set(std::move(cyl));
  w.initialize();
  w.advance(500);  // 1 ms: the tangential spring reaches the Coulomb limit
  double torque = 0.0;
  const int n = 1000;
  for (int s = 0; s < n; ++s) {
    w.step();
    torque += w.wall_state(k).torque.z() / n;
  }
  const double rho_now = std::hypot(w.particles().x[0].x(), w.particles().x[0].y());
  CHECK(torque == Approx(-mu * m * g * rho).epsilon(3e-3));
  CHECK(rho_now == Approx(rho).epsilon(1e-2));
  // the sphere is dragged along +y (the cap's surface velocity at (ρ, 0) is +ω ρ ŷ)
  const Vec3 v = w.particles().v[0];
  CHECK(v.y() == Approx(mu * g * (w.time_s())).epsilon(0.02));
  // and the power the wall puts in is the friction force times the surface speed
  CHECK(w.wall_state(k).power == Approx(mu * m * g * omega * rho).epsilon(1e-2));
}

TEST_CASE("a rotating 32-facet disc rotor drags a particle like the analytic cap") {
  // The same kinetic-friction torque as above, from the top face of make_disc_rotor (8 sides,
  // 32 triangles) turning about its own axis: here the facets themselves move (their vertices
  // are re-placed every step and the lists are rebuilt as they sweep past the particle).
  const double r = 2.0e-3, m = mass_of(r), g = 9.81, mu = 0.4, omega = 50.0, rho = 0.008;
  const ContactParams pp{1200.0, 200.0, 0.3, 0.0, 0.2};
  const ContactParams pw{2.0e4, 2.0e4, 0.5, 0.5, mu};
  WorldConfig c = quiet_config(2e-6, Vec3(-0.03, -0.03, -0.01), Vec3(0.03, 0.03, 0.05));
  c.gravity = Vec3(0, 0, -g);
  World w(c, pp, pw);
  const double thickness = 0.0016, z_top = 0.01 + 0.5 * thickness;
  const double delta_eq = m * g / pw.k_n;
  // on a ray between two face-triangle edges (angle π/8), well inside the octagon
  const double a = std::numbers::pi / 8;
  w.add_particle(Vec3(rho * std::cos(a), rho * std::sin(a), z_top + r - delta_eq), r, rho_s1);
  WallSet disc = make_disc_rotor("disc", Vec3(0, 0, 0.01), Vec3::UnitZ(), 0.0175, thickness, 8);
  disc.motion.omega_t_s = {0.0};
  disc.motion.omega_rad_s = {omega};
  const std::size_t k = w.add_wall_set(std::move(disc));
  w.initialize();
  w.advance(500);
  double torque = 0.0;
  const int n = 1000;
  for (int s = 0; s < n; ++s) {
    w.step();
    torque += w.wall_state(k).torque.z() / n;
  }
  CHECK(torque == Approx(-mu * m * g * rho).epsilon(5e-3));
  CHECK(w.wall_state(k).angle == Approx(omega * w.time_s()).epsilon(1e-12));
  CHECK(w.rebuild_count() > 1);  // the moving facets trigger rebuilds
}

TEST_CASE("prescribed motion: angular-speed table and a lifting cone") {
  WallMotion m;
  m.omega_t_s = {0.0, 30.0, 30.0, 60.0};
  m.omega_rad_s = {1.0, 1.0, 2.0, 2.0};  // a step at 30 s (a viscometer speed level)
  CHECK(m.omega_at(10.0) == 1.0);
  CHECK(m.omega_at(30.0) == 2.0);
  CHECK(m.omega_at(45.0) == 2.0);
  CHECK(m.omega_at(100.0) == 2.0);
  m.omega_t_s = {0.0, 10.0};
  m.omega_rad_s = {0.0, 1.0};  // a ramp
  CHECK(m.omega_at(5.0) == Approx(0.5));

  // a cone lifting at 50 mm/s from t = 0.01 s: after 0.03 s it has risen 1 mm
  const ContactParams p{1200.0, 200.0, 0.3, 0.1, 0.3};
  World w(quiet_config(1e-5, Vec3(-0.06, -0.06, -0.01), Vec3(0.06, 0.06, 0.1)), p, p);
  w.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
  WallSet cone = make_cone("cone", Vec3::Zero(), Vec3::UnitZ(), 0.045, 0.020, 0.0, 0.075);
  cone.motion.velocity = Vec3(0, 0, 0.05);
  cone.motion.start_s = 0.01;
  const std::size_t k = w.add_wall_set(std::move(cone));
  w.initialize();
  w.advance(3000);
  CHECK(w.wall_state(k).offset.z() == Approx(0.05 * 0.02).epsilon(1e-9));
  CHECK(w.wall_state(k).profile_origin.z() == Approx(0.001).epsilon(1e-9));
}
