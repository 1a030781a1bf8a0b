// Rigid clump: construction by merge (momentum-conserving) and the rotation integrator.
#include "dem/clump_body.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace thixodem::dem {

namespace {

// One member during a merge, world frame.
struct WorldMember {
  std::uint32_t id;
  double radius;
  double mass;
  Vec3 x;
};

void add_sphere_inertia(Eigen::Matrix3d& I, double mass, double radius, const Vec3& d) {
  // own inertia of a solid sphere + parallel-axis term m (|d|² 𝟙 − d dᵀ)
  I += (0.4 * mass * radius * radius + mass * d.squaredNorm()) * Eigen::Matrix3d::Identity() -
       mass * d * d.transpose();
}

void check_sphere(double mass, double radius, std::uint32_t id) {
  if (!(std::isfinite(mass) && mass > 0.0) || !(std::isfinite(radius) && radius > 0.0)) {
    throw std::invalid_argument("clump merge: particle " + std::to_string(id) +
                                " needs a positive finite mass and radius");
  }
}

}  // namespace

Eigen::Matrix3d sphere_set_inertia(std::span<const SphereState> spheres, const Vec3& origin) {
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (const SphereState& s : spheres) add_sphere_inertia(I, s.mass, s.radius, s.x - origin);
  return I;
}

ClumpBody merge_into_clump(std::span<const SphereState> spheres,
                           std::span<const ClumpBody* const> clumps) {
  std::vector<WorldMember> all;
  double M = 0.0;
  Vec3 first_moment = Vec3::Zero();
  Vec3 P = Vec3::Zero();  // linear momentum

  for (const SphereState& s : spheres) {
    check_sphere(s.mass, s.radius, s.id);
    all.push_back({s.id, s.radius, s.mass, s.x});
    M += s.mass;
    first_moment += s.mass * s.x;
    P += s.mass * s.v;
  }
  for (const ClumpBody* c : clumps) {
    if (c == nullptr || c->members.empty()) {
      throw std::invalid_argument("clump merge: an input clump is null or has no member");
    }
    const Eigen::Matrix3d R = clump_rotation(*c);
    for (const ClumpMember& m : c->members) {
      check_sphere(m.mass, m.radius, m.particle_id);
      all.push_back({m.particle_id, m.radius, m.mass, c->x_com + R * m.offset_body});
    }
    M += c->mass;
    first_moment += c->mass * c->x_com;
    P += c->mass * c->v_com;
  }
  if (all.empty()) throw std::invalid_argument("clump merge: nothing to merge");
  {
    std::vector<std::uint32_t> ids;
    ids.reserve(all.size());
    for (const WorldMember& m : all) ids.push_back(m.id);
    std::sort(ids.begin(), ids.end());
    const auto dup = std::adjacent_find(ids.begin(), ids.end());
    if (dup != ids.end()) {
      throw std::invalid_argument("clump merge: particle " + std::to_string(*dup) +
                                  " appears more than once");
    }
  }

  const Vec3 X = first_moment / M;
  const Vec3 V = P / M;

  // Angular momentum about the new centre of mass, world frame.
  Vec3 L = Vec3::Zero();
  for (const SphereState& s : spheres) {
    L += s.mass * (s.x - X).cross(s.v - V) + 0.4 * s.mass * s.radius * s.radius * s.omega;
  }
  for (const ClumpBody* c : clumps) L += c->L + c->mass * (c->x_com - X).cross(c->v_com - V);

  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (const WorldMember& m : all) add_sphere_inertia(I, m.mass, m.radius, m.x - X);

  // Principal frame: columns of R0 are the principal axes in world coordinates, eigenvalues in
  // ascending order. Make it a proper rotation so that it maps to a unit quaternion.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
  if (eig.info() != Eigen::Success) {
    throw std::runtime_error("clump merge: inertia tensor eigen-decomposition failed");
  }
  Eigen::Matrix3d R0 = eig.eigenvectors();
  if (R0.determinant() < 0.0) R0.col(2) = -R0.col(2);

  ClumpBody b;
  b.mass = M;
  b.x_com = X;
  b.v_com = V;
  b.q = Eigen::Quaterniond(R0).normalized();
  b.principal_moments = eig.eigenvalues();
  b.L = L;
  const Eigen::Matrix3d Rq = b.q.toRotationMatrix();
  b.members.reserve(all.size());
  for (const WorldMember& m : all) {
    b.members.push_back({m.id, m.radius, m.mass, Rq.transpose() * (m.x - X)});
  }
  return b;
}

Eigen::Matrix3d clump_inertia_world(const ClumpBody& b) {
  const Eigen::Matrix3d R = clump_rotation(b);
  return R * b.principal_moments.asDiagonal() * R.transpose();
}

double clump_kinetic_energy(const ClumpBody& b) {
  const Vec3 pi = b.q.conjugate() * b.L;
  return 0.5 * b.mass * b.v_com.squaredNorm() +
         0.5 * pi.cwiseProduct(pi).cwiseQuotient(b.principal_moments).sum();
}

void clump_member_states(const ClumpBody& b, std::span<SphereState> out) {
  if (out.size() != b.members.size()) {
    throw std::invalid_argument("clump_member_states: output size differs from member count");
  }
  const Eigen::Matrix3d R = clump_rotation(b);
  const Vec3 omega = clump_omega(b);
  for (std::size_t k = 0; k < b.members.size(); ++k) {
    const ClumpMember& m = b.members[k];
    const Vec3 d = R * m.offset_body;
    out[k] = {m.particle_id, b.x_com + d, b.v_com + omega.cross(d), omega, m.radius, m.mass};
  }
}

namespace {

// Exact flow of H_k = π_k²/(2 I_k) over h: the body turns about its principal axis k by
// θ = π_k h / I_k (q ← q ⊗ (cos θ/2, sin θ/2 e_k)) and the body-frame momentum turns by −θ
// about the same axis, so that L = R π stays fixed.
void principal_axis_flow(Eigen::Quaterniond& q, Vec3& pi, const Vec3& I, int k, double h) {
  const double half = 0.5 * pi[k] / I[k] * h;
  const double ch = std::cos(half);
  const double sh = std::sin(half);
  const double c = ch * ch - sh * sh;  // cos θ
  const double s = 2.0 * sh * ch;      // sin θ
  const int a = (k + 1) % 3;
  const int bb = (k + 2) % 3;
  const double pa = pi[a];
  const double pb = pi[bb];
  pi[a] = c * pa + s * pb;
  pi[bb] = -s * pa + c * pb;
  Vec3 axis = Vec3::Zero();
  axis[k] = sh;
  q = q * Eigen::Quaterniond(ch, axis.x(), axis.y(), axis.z());
}

}  // namespace

void clump_rotate_free(ClumpBody& b, double dt) {
  Vec3 pi = b.q.conjugate() * b.L;
  const Vec3& I = b.principal_moments;
  principal_axis_flow(b.q, pi, I, 0, 0.5 * dt);
  principal_axis_flow(b.q, pi, I, 1, 0.5 * dt);
  principal_axis_flow(b.q, pi, I, 2, dt);
  principal_axis_flow(b.q, pi, I, 1, 0.5 * dt);
  principal_axis_flow(b.q, pi, I, 0, 0.5 * dt);
  b.q.normalize();
  // b.L (world) is untouched: torque-free rotation conserves it exactly.
}

void clump_drift(ClumpBody& b, double dt) {
  b.x_com += dt * b.v_com;
  clump_rotate_free(b, dt);
}

}  // namespace thixodem::dem
