#pragma once
// "One geometry, a law chosen per pair state, per-contact history owned by the law."
//
// The contact pass (dem/contact_pass_kernel.hpp) computes the sphere–sphere geometry of every
// listed pair once and dispatches on the entry's PairState with a switch — no virtual call:
//   dispersed  → the viscous damping contact (dem/contact_law_viscous.hpp), while δ > 0;
//   bonded     → the viscous contact while touching, exactly as a dispersed pair (PFC-2004: the
//                bond acts in parallel with the contact springs) PLUS the bonded law's policy,
//                every step, touching or not (the list keeps bonded pairs at any distance);
//                both in a sweep of their own after the dispersed pairs';
//   same_clump → nothing (such pairs are dropped from the list at the next rebuild).
// The bonded-pair law is a compile-time policy of the pass (a template parameter of
// pass_range), so a law such as the parallel bond (dem/bond_network.hpp BondPassPolicy over
// dem/parallel_bond.hpp's step_bond) is inlined into the loop; the law registered with the world
// (World::set_bonded_law, dem/bonded_law.hpp) hands the engine that instantiation once per
// step. A policy has
//     static constexpr bool active;
//     void apply(std::int32_t law_slot, const PairKinematics& k, int buffer, PairLoad& out);
// law_slot is the list entry's slot (dem/pair_list.hpp), carried across rebuilds; `buffer` is
// the per-thread buffer index (queue breaks per buffer, apply them in end_of_step, in order).
#include <cstdint>

#include "dem/vec3.hpp"

namespace thixodem::dem {

// Geometry and kinematics of one pair (i < j), in the conventions of dem/contact_law_viscous.hpp
// and of dem/parallel_bond.hpp's BondKinematics (n from i to j; arms to the contact point
// x_c = x_i + arm_i n = x_j − arm_j n; v_rel = velocity of j's contact point relative to i's).
struct PairKinematics {
  std::uint32_t i = 0, j = 0;  // current indices
  Vec3 n = Vec3::UnitX();
  double distance = 0.0;  // |x_j − x_i|
  double overlap = 0.0;   // r_i + r_j − distance (negative: a gap)
  double arm_i = 0.0, arm_j = 0.0;
  Vec3 v_rel = Vec3::Zero();
  Vec3 omega_i = Vec3::Zero(), omega_j = Vec3::Zero();
  double dt = 0.0;
};

// Loads a pair law adds: force on j (−force_j on i) and torques about each centre.
struct PairLoad {
  Vec3 force_j = Vec3::Zero();
  Vec3 torque_i = Vec3::Zero();
  Vec3 torque_j = Vec3::Zero();
};

// The policy of a pass without bonds (or with the bonds evaluated by their own pass): bonded
// pairs get the contact law only.
struct NoBondedLaw {
  static constexpr bool active = false;
  void apply(std::int32_t /*law_slot*/, const PairKinematics& /*k*/, int /*buffer*/,
             PairLoad& /*out*/) const {}
};

}  // namespace thixodem::dem
