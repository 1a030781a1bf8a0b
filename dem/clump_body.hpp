#pragma once
// Rigid clump of member spheres: the chemically bonded (hydrate-clumped) particles of the paper
// (§2.1, Fig. 1(c): "The mass of a clumped particle is equal to total mass of chemically bonded
// particles. The motion ... is the translational movement of its center and the rotation of the
// whole."). Clumps never split; merges keep linear and angular momentum.
//
// Engine-independent: plain data + functions on Eigen types. In the engine's step
// (dem/step_extension.hpp) a clump extension
//   1. after_drift: clump_half_kick(body, dt/2), clump_drift(body, dt), then writes member
//      positions/velocities/spins into the particle arrays (clump_member_states),
//   2. (the contact pass accumulates loads on member particles as on any particle),
//   3. after_kick: clump_clear_loads, clump_add_member_load for every member with its reduced
//      force (which already holds m g) and torque, clump_half_kick(body, dt/2), and writes the
//      member velocities/spins again. Use clump_add_gravity only where member loads lack m g.
// That is velocity Verlet for the centre of mass and the Dullweber–Leimkuhler–McLachlan
// symplectic splitting (the rotation part of "NO_SQUISH", Miller et al. 2002) for the rotation:
// angular momentum is conserved exactly for torque-free motion and the energy error stays bounded
// (no drift). docs/BONDS_CLUMPS.md gives the reasons and the measured numbers.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "dem/vec3.hpp"

namespace thixodem::dem {

// One free sphere as the engine holds it (the input of a merge, the output of member updates).
struct SphereState {
  std::uint32_t id = 0;       // persistent particle id
  Vec3 x = Vec3::Zero();      // centre, m
  Vec3 v = Vec3::Zero();      // m/s
  Vec3 omega = Vec3::Zero();  // rad/s, world frame
  double radius = 0.0;        // m
  double mass = 0.0;          // kg
};

struct ClumpMember {
  std::uint32_t particle_id = 0;
  double radius = 0.0;
  double mass = 0.0;
  Vec3 offset_body = Vec3::Zero();  // x_k − x_com in the principal frame
};

struct ClumpBody {
  std::vector<ClumpMember> members;
  double mass = 0.0;                                      // Σ m_k, kg
  Vec3 x_com = Vec3::Zero();                              // m
  Vec3 v_com = Vec3::Zero();                              // m/s
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // principal (body) frame → world
  Vec3 principal_moments = Vec3::Zero();                  // I_1 ≤ I_2 ≤ I_3, kg·m²
  Vec3 L = Vec3::Zero();                                  // angular momentum about x_com, world
  Vec3 force = Vec3::Zero();                              // accumulated this step, N (world)
  Vec3 torque = Vec3::Zero();                             // accumulated, N·m about x_com (world)
};

// Inertia tensor about `origin` of spheres (parallel-axis theorem):
//   I = Σ_k [ (2/5) m_k r_k² 𝟙 + m_k (|d_k|² 𝟙 − d_k d_kᵀ) ],  d_k = x_k − origin.
// Each member keeps its own full mass and sphere inertia, so where members overlap the shared
// lens is counted twice: mass is conserved exactly (paper: clump mass = Σ member masses) at the
// price of a geometric mismatch — the lens of two equal spheres overlapping by 5 % of r is 0.05 %
// of their volume (1.6 % at 30 %), and it sits near the centre, so its share of I is smaller.
Eigen::Matrix3d sphere_set_inertia(std::span<const SphereState> spheres, const Vec3& origin);

// Merge free spheres and existing clumps into one new clump. Conserves the total mass, the
// linear momentum and the angular momentum (members' orbital angular momentum about the new
// centre of mass, their spins (2/5) m r² ω, and each old clump's L plus its orbital part).
// Kinetic energy is not conserved (a merge is perfectly inelastic). Throws std::invalid_argument
// when there is nothing to merge, a mass or radius is not positive, or a particle id repeats.
ClumpBody merge_into_clump(std::span<const SphereState> spheres,
                           std::span<const ClumpBody* const> clumps = {});

inline Eigen::Matrix3d clump_rotation(const ClumpBody& b) { return b.q.toRotationMatrix(); }

// World-frame inertia tensor about the centre of mass: R diag(I_1, I_2, I_3) Rᵀ.
Eigen::Matrix3d clump_inertia_world(const ClumpBody& b);

// Angular velocity ω = I_world⁻¹ L (world frame), computed in the principal frame.
inline Vec3 clump_omega(const ClumpBody& b) {
  const Vec3 pi = b.q.conjugate() * b.L;
  return b.q * pi.cwiseQuotient(b.principal_moments);
}

// ½ M v² + ½ Σ π_k²/I_k, J.
double clump_kinetic_energy(const ClumpBody& b);

// Total angular momentum about a fixed point: L + M (x_com − origin) × v_com.
inline Vec3 clump_angular_momentum_about(const ClumpBody& b, const Vec3& origin) {
  return b.L + b.mass * (b.x_com - origin).cross(b.v_com);
}

// Member kinematics from the body; R = clump_rotation(b), omega = clump_omega(b) computed once.
inline Vec3 clump_member_position(const ClumpBody& b, const Eigen::Matrix3d& R, std::size_t k) {
  return b.x_com + R * b.members[k].offset_body;
}
inline Vec3 clump_member_velocity(const ClumpBody& b, const Eigen::Matrix3d& R, const Vec3& omega,
                                  std::size_t k) {
  return b.v_com + omega.cross(R * b.members[k].offset_body);
}
// All members at once (their spin is the body's ω). `out` must hold members.size() entries.
void clump_member_states(const ClumpBody& b, std::span<SphereState> out);

// Load accumulation (world frame). A contact force F at point x_c adds F and (x_c − x_com) × F.
inline void clump_clear_loads(ClumpBody& b) {
  b.force.setZero();
  b.torque.setZero();
}
inline void clump_add_contact_force(ClumpBody& b, const Vec3& x_contact, const Vec3& F) {
  b.force += F;
  b.torque += (x_contact - b.x_com).cross(F);
}
// Reduce a member's accumulated engine loads: force F_k and torque T_k about the member's own
// centre x_k. (x_c − x_com) × F = (x_c − x_k) × F + (x_k − x_com) × F, so this equals adding each
// contact separately; it lets the engine keep its per-particle accumulators (and threads).
inline void clump_add_member_load(ClumpBody& b, const Vec3& x_member, const Vec3& F,
                                  const Vec3& T_about_member) {
  b.force += F;
  b.torque += T_about_member + (x_member - b.x_com).cross(F);
}
inline void clump_add_torque(ClumpBody& b, const Vec3& T) { b.torque += T; }
// Gravity acts at the centre of mass (Σ (x_k − x_com) × m_k g = 0): force M g, no torque.
inline void clump_add_gravity(ClumpBody& b, const Vec3& g) { b.force += b.mass * g; }

// Kick: v_com += (F/M) h, L += T h (h = dt/2 in velocity Verlet).
inline void clump_half_kick(ClumpBody& b, double h) {
  b.v_com += (h / b.mass) * b.force;
  b.L += h * b.torque;
}

// Torque-free rotation over dt by the symmetric splitting R1(dt/2) R2(dt/2) R3(dt) R2(dt/2)
// R1(dt/2): each R_k is the exact flow of π_k²/(2 I_k), a rotation of the body about its
// principal axis k by θ = π_k dt/I_k with the body-frame momentum π rotated by −θ, so the world
// angular momentum L = R π is unchanged by construction. q is renormalised afterwards.
void clump_rotate_free(ClumpBody& b, double dt);

// Drift: x_com += v_com dt, then clump_rotate_free(b, dt).
void clump_drift(ClumpBody& b, double dt);

}  // namespace thixodem::dem
