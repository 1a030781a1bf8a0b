// The viscous damping contact law on its own (dem/contact_law_viscous.hpp), against hand
// calculations of its equations.
#include <catch2/catch.hpp>

#include "dem/contact_law_viscous.hpp"
#include "dem/contact_params.hpp"
#include "dem/errors.hpp"

using namespace thixodem::dem;

TEST_CASE("viscous law: normal spring and dashpot as a fraction of critical damping") {
  const ContactParams p{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ViscousCoefficients c = viscous_coefficients(p);
  const double m_eff = 2.0e-5, delta = 1e-5, v_n = -0.01;  // approaching
  Vec3 xi = Vec3::Zero();
  const Vec3 n = Vec3(1.0, 2.0, 2.0) / 3.0;
  const ViscousForce f = viscous_contact(n, delta, v_n * n, std::sqrt(m_eff), c, 1e-5, false, xi);
  // f_n = k δ − c v_n, c = 2 C √(m* k)
  const double c_n = 2.0 * 0.3 * std::sqrt(m_eff * 1200.0);
  CHECK(f.f_n == Approx(1200.0 * delta - c_n * v_n).epsilon(1e-14));
  CHECK(f.f_t.norm() == Approx(0.0).margin(1e-18));  // no tangential motion
}

TEST_CASE("viscous law: no tension — a separating dashpot never pulls") {
  const ViscousCoefficients c = viscous_coefficients({1200.0, 200.0, 0.9, 0.0, 0.2});
  Vec3 xi = Vec3::Zero();
  const Vec3 n = Vec3::UnitZ();
  // tiny overlap, fast separation: k δ − c v_n < 0 → clamped to 0
  const ViscousForce f = viscous_contact(n, 1e-9, Vec3(0, 0, 1.0), std::sqrt(1e-5), c, 1e-5, true, xi);
  CHECK(f.f_n == 0.0);
}

TEST_CASE("viscous law: tangential spring accumulates v_t dt and slips at the Coulomb limit") {
  const ContactParams p{1000.0, 400.0, 0.0, 0.0, 0.5};
  const ViscousCoefficients c = viscous_coefficients(p);
  const Vec3 n = Vec3::UnitZ();
  const double delta = 1e-4;  // f_n = 0.1 N, Coulomb limit 0.05 N
  const double dt = 1e-5;
  const Vec3 vt(0.01, 0.0, 0.0);
  Vec3 xi = Vec3::Zero();
  ViscousForce f{};
  bool touching = false;
  // elastic stage: F_t = −k_s ξ, ξ = v_t t, until k_s v_t t = μ f_n: t = 0.05/(400·0.01) = 12.5 ms
  for (int k = 0; k < 1000; ++k) {  // 10 ms
    f = viscous_contact(n, delta, vt, 1.0, c, dt, touching, xi);
    touching = true;
  }
  CHECK(f.f_t.x() == Approx(-400.0 * 0.01 * 1000 * dt).epsilon(1e-10));
  for (int k = 0; k < 1000; ++k) f = viscous_contact(n, delta, vt, 1.0, c, dt, true, xi);
  // sliding: |F_t| = μ f_n, opposing v_t; the spring holds exactly the Coulomb force (ξ = −F_t/k_s)
  CHECK(f.f_t.x() == Approx(-0.5 * 0.1).epsilon(1e-12));
  CHECK(xi.x() == Approx(0.05 / 400.0).epsilon(1e-12));
}

TEST_CASE("viscous law: slip never lengthens the tangential spring (no energy from nothing)") {
  // A fast oblique impact with tangential damping: the dashpot alone exceeds the Coulomb
  // limit. The spring after the step must not be longer than the trial spring ξ + v_t Δt (that
  // would be elastic energy no force paid for), and the force lies on the Coulomb cone.
  const ContactParams p{35.0, 15.0, 0.3, 0.1, 0.2};  // series 3
  const ViscousCoefficients c = viscous_coefficients(p);
  const double m_eff = 1.5e-4, dt = 1e-6, delta = 5e-5;
  const Vec3 n = Vec3::UnitZ(), v_rel(0.3, 0.0, -0.26);
  Vec3 xi(4e-5, 0.0, 0.0);
  const Vec3 trial = xi + Vec3(0.3, 0.0, 0.0) * dt;
  const ViscousForce f = viscous_contact(n, delta, v_rel, std::sqrt(m_eff), c, dt, true, xi);
  REQUIRE(f.f_t.norm() == Approx(0.2 * f.f_n).epsilon(1e-12));  // it slips
  CHECK(f.f_t.x() < 0.0);                                        // against the sliding
  CHECK(xi.norm() <= trial.norm() * (1.0 + 1e-14));
}

TEST_CASE("viscous law: the stored spring is rotated into the new tangent plane, length kept") {
  Vec3 xi(1e-6, 0.0, 0.0);
  const double len = xi.norm();
  // the normal tilts by 0.3 rad towards x: the old ξ has a normal component now
  const double a = 0.3;
  const Vec3 n(std::sin(a), 0.0, std::cos(a));
  rotate_spring_into_plane(xi, n);
  CHECK(std::abs(xi.dot(n)) < 1e-20);
  CHECK(xi.norm() == Approx(len).epsilon(1e-14));
  // a small tilt uses the series branch; same property
  Vec3 xs(2e-6, 1e-6, 0.0);
  const double ls = xs.norm();
  const Vec3 m = Vec3(1e-4, -2e-4, 1.0).normalized();
  rotate_spring_into_plane(xs, m);
  CHECK(std::abs(xs.dot(m)) < 1e-20);
  CHECK(xs.norm() == Approx(ls).epsilon(1e-15));
}

TEST_CASE("restitution of the no-tension linear spring-dashpot: closed form limits") {
  CHECK(restitution_no_tension(0.0) == Approx(1.0).epsilon(1e-15));
  // the no-tension rebound is always livelier than the overlap-based textbook value
  for (double z : {0.05, 0.1, 0.3, 0.6, 0.9})
    CHECK(restitution_no_tension(z) > restitution_overlap_based(z));
  // inverse of the textbook formula
  CHECK(restitution_overlap_based(damping_for_restitution_overlap_based(0.4)) == Approx(0.4).epsilon(1e-14));
  // the benchmark's C_n = 0.28 is the textbook e = 0.4 reading (bench-scene.md)
  CHECK(restitution_overlap_based(0.28) == Approx(0.4).epsilon(0.01));
}

TEST_CASE("contact parameters: zero or negative stiffness and bad damping are refused") {
  CHECK_NOTHROW(check_contact_params({1200, 200, 0.3, 0.1, 0.2}, "pp"));
  CHECK_THROWS_AS(check_contact_params({0, 200, 0.3, 0.1, 0.2}, "pp"), SetupError);
  CHECK_THROWS_AS(check_contact_params({1200, -1, 0.3, 0.1, 0.2}, "pp"), SetupError);
  CHECK_THROWS_AS(check_contact_params({1200, 200, 1.0, 0.1, 0.2}, "pp"), SetupError);
  CHECK_THROWS_AS(check_contact_params({1200, 200, 0.3, -0.1, 0.2}, "pp"), SetupError);
  CHECK_THROWS_AS(check_contact_params({1200, 200, 0.3, 0.1, -0.2}, "pp"), SetupError);
  CHECK_THROWS_WITH(check_contact_params({-5, 200, 0.3, 0.1, 0.2}, "wall 'beaker' contact"),
                    Catch::Contains("wall 'beaker' contact: k_n = -5"));
}
