// Rigid clump construction: mass properties of known shapes, principal frame, merges that keep
// linear and angular momentum, member kinematics and load reduction.
#include "clump_test_support.hpp"

#include <catch2/catch.hpp>

#include <random>
#include <stdexcept>
#include <vector>

using namespace thixodem::dem;
using namespace clump_test;

namespace {

double max_abs(const Eigen::Matrix3d& A) { return A.cwiseAbs().maxCoeff(); }

Vector3d total_momentum(const std::vector<SphereState>& s) {
  Vector3d P = Vector3d::Zero();
  for (const SphereState& p : s) P += p.mass * p.v;
  return P;
}

// Angular momentum of free spheres about a fixed point: orbital + spin (2/5) m r² ω.
Vector3d total_angular_momentum(const std::vector<SphereState>& s, const Vector3d& o) {
  Vector3d L = Vector3d::Zero();
  for (const SphereState& p : s) {
    L += p.mass * (p.x - o).cross(p.v) + 0.4 * p.mass * p.radius * p.radius * p.omega;
  }
  return L;
}

std::vector<SphereState> random_moving_spheres(std::mt19937& rng, std::uint32_t first_id, int count,
                                               const Vector3d& centre) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> radius(1.5e-3, 3.0e-3);
  std::vector<SphereState> s;
  for (int k = 0; k < count; ++k) {
    SphereState p = sphere(first_id + static_cast<std::uint32_t>(k),
                           centre + 5e-3 * Vector3d(u(rng), u(rng), u(rng)), radius(rng));
    p.v = 0.05 * Vector3d(u(rng), u(rng), u(rng));
    p.omega = 20.0 * Vector3d(u(rng), u(rng), u(rng));
    s.push_back(p);
  }
  return s;
}

}  // namespace

TEST_CASE("clump of two equal touching spheres: analytic inertia tensor and principal frame") {
  // Along the line of centres: I_∥ = 2·(2/5) m r² = 0.8 m r²; across: 2·((2/5) m r² + m r²) = 2.8 m
  // r².
  const Eigen::Matrix3d R = tilt();
  const Vector3d axis = R * Vector3d::UnitX();
  const Vector3d c(0.1, 0.2, -0.05);
  const std::vector<SphereState> s = {sphere(1, c - r * axis), sphere(2, c + r * axis)};
  const ClumpBody b = merge_into_clump(s);
  const double m = mass_of(r);
  CHECK(b.mass == Approx(2.0 * m).epsilon(1e-15));
  CHECK((b.x_com - c).norm() < 1e-15);
  CHECK(b.principal_moments[0] == Approx(0.8 * m * r * r).epsilon(1e-12));
  CHECK(b.principal_moments[1] == Approx(2.8 * m * r * r).epsilon(1e-12));
  CHECK(b.principal_moments[2] == Approx(2.8 * m * r * r).epsilon(1e-12));
  // first principal axis = line of centres
  const Vector3d e1 = b.q * Vector3d::UnitX();
  CHECK(std::abs(e1.dot(axis)) == Approx(1.0).epsilon(1e-12));
  const Eigen::Matrix3d I_expected =
      m * r * r * (2.8 * Eigen::Matrix3d::Identity() - 2.0 * axis * axis.transpose());
  CHECK(max_abs(clump_inertia_world(b) - I_expected) < 1e-12 * m * r * r);
  CHECK(max_abs(sphere_set_inertia(s, c) - I_expected) < 1e-12 * m * r * r);
  // body-frame offsets ±r along the body x axis
  CHECK(std::abs(std::abs(b.members[0].offset_body.x()) - r) < 1e-15);
  CHECK(b.members[0].offset_body.tail<2>().norm() < 1e-15);
  CHECK(b.members[0].particle_id == 1);
  CHECK(b.members[1].particle_id == 2);
}

TEST_CASE(
    "clump of three touching spheres in a triangle: analytic inertia, proper principal frame") {
  // Side 2r, centroid distance 2r/√3: Σ m ρ² = 4 m r². In-plane axes: 1.2 + 2 = 3.2 m r²;
  // normal axis: 1.2 + 4 = 5.2 m r².
  const Eigen::Matrix3d R = tilt();
  const Vector3d c(-0.02, 0.01, 0.3);
  const double rho = 2.0 * r / std::sqrt(3.0);
  std::vector<SphereState> s;
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 3.0;
    s.push_back(sphere(static_cast<std::uint32_t>(k),
                       c + R * Vector3d(rho * std::cos(a), rho * std::sin(a), 0.0)));
  }
  const ClumpBody b = merge_into_clump(s);
  const double m = mass_of(r);
  CHECK(b.principal_moments[0] == Approx(3.2 * m * r * r).epsilon(1e-12));
  CHECK(b.principal_moments[1] == Approx(3.2 * m * r * r).epsilon(1e-12));
  CHECK(b.principal_moments[2] == Approx(5.2 * m * r * r).epsilon(1e-12));
  const Vector3d e3 = b.q * Vector3d::UnitZ();
  CHECK(std::abs(e3.dot(R * Vector3d::UnitZ())) == Approx(1.0).epsilon(1e-12));
  CHECK(clump_rotation(b).determinant() == Approx(1.0).epsilon(1e-14));
  CHECK(std::abs(b.q.norm() - 1.0) < 1e-15);
}

TEST_CASE("clump body frame: offsets rebuild the members, the body inertia is diagonal") {
  std::mt19937 rng(42);
  const std::vector<SphereState> s = random_moving_spheres(rng, 100, 6, Vector3d(0.01, 0.02, 0.03));
  const ClumpBody b = merge_into_clump(s);
  const Eigen::Matrix3d R = clump_rotation(b);
  Vector3d first_moment = Vector3d::Zero();
  Eigen::Matrix3d I_body = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < s.size(); ++k) {
    CHECK((clump_member_position(b, R, k) - s[k].x).norm() < 1e-15);
    const ClumpMember& m = b.members[k];
    first_moment += m.mass * m.offset_body;
    I_body += (0.4 * m.mass * m.radius * m.radius + m.mass * m.offset_body.squaredNorm()) *
                  Eigen::Matrix3d::Identity() -
              m.mass * m.offset_body * m.offset_body.transpose();
  }
  const double scale = b.principal_moments.maxCoeff();
  CHECK(first_moment.norm() < 1e-14 * b.mass * 1e-2);  // Σ m d = 0 (offsets ~1e-2 m)
  CHECK(max_abs(I_body - Eigen::Matrix3d(b.principal_moments.asDiagonal())) < 1e-12 * scale);
  CHECK(b.principal_moments[0] <= b.principal_moments[1]);
  CHECK(b.principal_moments[1] <= b.principal_moments[2]);
  CHECK(max_abs(clump_inertia_world(b) - sphere_set_inertia(s, b.x_com)) < 1e-12 * scale);
}

TEST_CASE("merging moving spheres keeps mass, linear and angular momentum") {
  std::mt19937 rng(7);
  const std::vector<SphereState> s = random_moving_spheres(rng, 0, 5, Vector3d(0.1, -0.2, 0.05));
  const ClumpBody b = merge_into_clump(s);
  double mass = 0.0;
  double kinetic = 0.0;
  for (const SphereState& p : s) {
    mass += p.mass;
    kinetic += 0.5 * p.mass * p.v.squaredNorm() +
               0.5 * 0.4 * p.mass * p.radius * p.radius * p.omega.squaredNorm();
  }
  const Vector3d P = total_momentum(s);
  CHECK(b.mass == Approx(mass).epsilon(1e-15));
  CHECK((b.mass * b.v_com - P).norm() < 1e-14 * P.norm());
  for (const Vector3d& origin : {Vector3d(0, 0, 0), Vector3d(1.0, -2.0, 0.5)}) {
    const Vector3d L = total_angular_momentum(s, origin);
    CHECK((clump_angular_momentum_about(b, origin) - L).norm() < 1e-12 * L.norm());
  }
  // a perfectly inelastic merge never creates kinetic energy
  CHECK(clump_kinetic_energy(b) <= kinetic);
  // the members now move rigidly: their momenta reproduce the body's
  std::vector<SphereState> members(b.members.size());
  clump_member_states(b, members);
  CHECK((total_momentum(members) - P).norm() < 1e-14 * P.norm());
  const Vector3d L0 = total_angular_momentum(s, Vector3d::Zero());
  CHECK((total_angular_momentum(members, Vector3d::Zero()) - L0).norm() < 1e-12 * L0.norm());
}

TEST_CASE("merging a clump with spheres and another clump keeps momenta and mass properties") {
  std::mt19937 rng(11);
  const std::vector<SphereState> a = random_moving_spheres(rng, 0, 3, Vector3d(0.0, 0.0, 0.0));
  const std::vector<SphereState> c = random_moving_spheres(rng, 10, 4, Vector3d(0.02, 0.0, 0.01));
  const std::vector<SphereState> free = random_moving_spheres(rng, 20, 2, Vector3d(0.0, 0.02, 0.0));
  ClumpBody A = merge_into_clump(a);
  ClumpBody C = merge_into_clump(c);
  // let the clumps move a little first, so their orientation is not the creation one
  clump_drift(A, 1e-3);
  clump_drift(C, 2e-3);
  std::vector<SphereState> am(A.members.size()), cm(C.members.size());
  clump_member_states(A, am);
  clump_member_states(C, cm);
  std::vector<SphereState> everything = am;
  everything.insert(everything.end(), cm.begin(), cm.end());
  everything.insert(everything.end(), free.begin(), free.end());

  const ClumpBody* parts[] = {&A, &C};
  const ClumpBody merged = merge_into_clump(free, parts);
  CHECK(merged.members.size() == 9);
  CHECK(merged.mass == Approx(A.mass + C.mass + free[0].mass + free[1].mass).epsilon(1e-15));
  const Vector3d P = A.mass * A.v_com + C.mass * C.v_com + total_momentum(free);
  CHECK((merged.mass * merged.v_com - P).norm() < 1e-14 * P.norm());
  const Vector3d o(0.3, 0.1, -0.2);
  const Vector3d L = clump_angular_momentum_about(A, o) + clump_angular_momentum_about(C, o) +
                     total_angular_momentum(free, o);
  CHECK((clump_angular_momentum_about(merged, o) - L).norm() < 1e-12 * L.norm());
  // the same members merged as loose spheres give the same kinematics (they carry the same momenta)
  const ClumpBody direct = merge_into_clump(everything);
  CHECK((direct.x_com - merged.x_com).norm() < 1e-15);
  const double scale = merged.principal_moments.maxCoeff();
  CHECK(max_abs(clump_inertia_world(direct) - clump_inertia_world(merged)) < 1e-12 * scale);
  CHECK((direct.L - merged.L).norm() < 1e-12 * merged.L.norm());
  CHECK((direct.v_com - merged.v_com).norm() < 1e-14 * merged.v_com.norm());
}

TEST_CASE("clump member kinematics: rigid distances, v = v_com + omega x d, spin = omega") {
  std::vector<SphereState> s = cross_of_seven(Vector3d(0, 0, 0.1), tilt());
  for (SphereState& p : s) p.v = Vector3d(0.01, -0.02, 0.005);
  s[3].v += Vector3d(0.0, 0.0, 0.02);  // gives the merged body a spin
  ClumpBody b = merge_into_clump(s);
  REQUIRE(b.L.norm() > 0.0);
  std::vector<SphereState> before(b.members.size());
  clump_member_states(b, before);
  for (int k = 0; k < 500; ++k) clump_drift(b, 1e-4);
  std::vector<SphereState> after(b.members.size());
  clump_member_states(b, after);
  const Vector3d omega = clump_omega(b);
  for (std::size_t k = 0; k < after.size(); ++k) {
    for (std::size_t l = k + 1; l < after.size(); ++l) {
      const double d0 = (before[k].x - before[l].x).norm();
      CHECK((after[k].x - after[l].x).norm() == Approx(d0).epsilon(1e-13));
    }
    CHECK((after[k].v - (b.v_com + omega.cross(after[k].x - b.x_com))).norm() < 1e-15);
    CHECK((after[k].omega - omega).norm() <= 1e-15 * omega.norm());  // to rounding (FMA builds)
  }
  // ω = I⁻¹ L in the world frame
  CHECK((clump_inertia_world(b) * omega - b.L).norm() < 1e-12 * b.L.norm());
}

TEST_CASE("clump loads: member reduction equals per-contact accumulation, gravity has no torque") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<SphereState> s = cross_of_seven(Vector3d(0.01, 0.02, 0.03), tilt());
  ClumpBody per_contact = merge_into_clump(s);
  ClumpBody per_member = per_contact;
  clump_clear_loads(per_contact);
  clump_clear_loads(per_member);
  for (const SphereState& p : s) {
    Vector3d F_member = Vector3d::Zero();
    Vector3d T_member = Vector3d::Zero();
    for (int c = 0; c < 3; ++c) {  // three contacts on each member's surface
      const Vector3d nrm = Vector3d(u(rng), u(rng), u(rng)).normalized();
      const Vector3d x_c = p.x + p.radius * nrm;
      const Vector3d F = 1e-3 * Vector3d(u(rng), u(rng), u(rng));
      clump_add_contact_force(per_contact, x_c, F);
      F_member += F;
      T_member += (x_c - p.x).cross(F);
    }
    clump_add_member_load(per_member, p.x, F_member, T_member);
  }
  CHECK((per_contact.force - per_member.force).norm() < 1e-15 * per_contact.force.norm() + 1e-20);
  CHECK((per_contact.torque - per_member.torque).norm() < 1e-12 * per_contact.torque.norm());

  ClumpBody gravity_members = per_contact;
  clump_clear_loads(gravity_members);
  const Vector3d g(0.0, 0.0, -9.81);
  for (const SphereState& p : s)
    clump_add_member_load(gravity_members, p.x, p.mass * g, Vector3d::Zero());
  ClumpBody gravity_body = per_contact;
  clump_clear_loads(gravity_body);
  clump_add_gravity(gravity_body, g);
  CHECK((gravity_members.force - gravity_body.force).norm() < 1e-14 * gravity_body.force.norm());
  CHECK(gravity_members.torque.norm() < 1e-14 * gravity_body.force.norm() * 4 * r);
  CHECK(gravity_body.torque.norm() == 0.0);
}

TEST_CASE("bad merges are refused") {
  std::vector<SphereState> s = {sphere(1, Vector3d::Zero()), sphere(1, Vector3d(2 * r, 0, 0))};
  CHECK_THROWS_AS(merge_into_clump(s), std::invalid_argument);  // id twice
  CHECK_THROWS_AS(merge_into_clump(std::vector<SphereState>{}), std::invalid_argument);
  s[1].id = 2;
  s[1].mass = 0.0;
  CHECK_THROWS_AS(merge_into_clump(s), std::invalid_argument);
  s[1].mass = mass_of(r);
  const ClumpBody b = merge_into_clump(s);
  const ClumpBody* parts[] = {&b};
  CHECK_THROWS_AS(merge_into_clump(s, parts), std::invalid_argument);  // members 1, 2 again
  const ClumpBody* null_part[] = {nullptr};
  CHECK_THROWS_AS(merge_into_clump({}, null_part), std::invalid_argument);
  std::vector<SphereState> wrong_size(1);
  CHECK_THROWS_AS(clump_member_states(b, wrong_size), std::invalid_argument);
}
