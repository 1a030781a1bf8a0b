#pragma once
// The rigid clumps inside the engine: the chemically bonded particles of the paper (§2.1,
// Fig. 1(c)) as a StepExtension of dem/world.hpp. The bodies are dem/clump_body.hpp's
// ClumpBody (mass properties, principal frame, quaternion, angular momentum L; velocity Verlet +
// Dullweber–Leimkuhler–McLachlan rotation).
//
// Members stay ordinary engine particles — the contact pass computes their contacts with the
// member's own radius and law ("clump–anything contacts use the contact law of the member") —
// but the engine's integrator skips them (Particles::clump ≥ 0) and the pair search drops
// member–member pairs (dem/neighbor_grid.cpp). The hooks (dem/step_extension.hpp order):
//   after_drift — every body: half kick with the loads of the last evaluation, drift (x_com and
//                 the free rotation), then member x, v, ω written into the particle arrays
//                 (so the list check and the contact pass see them where the body put them);
//   after_kick  — every body: loads gathered from its members (their reduced force, which
//                 holds m g, and torque: F_k and T_k + (x_k − x_com) × F_k), half kick, member
//                 v, ω written again.
// Bodies are independent, so both loops run in parallel over bodies (deterministic).
//
// Clump indices: body c of bodies() is the value of Particles::clump of its members. A merge
// puts the new body into the slot of the lowest clump it absorbs (so merging particles into an
// existing clump keeps its index and leaves its members' marks alone), or appends it; each
// other absorbed slot is filled by the last body (swap-remove), and only that body's members
// are renumbered (World::set_clump). A merge's work is thus the involved bodies' members, never
// a walk over every clump. Clumps never split.
#include <cstdint>
#include <span>
#include <vector>

#include "dem/clump_body.hpp"
#include "dem/step_extension.hpp"

namespace thixodem::dem {

class World;

struct ClumpSystemCheckpoint {
  std::vector<ClumpBody> bodies;  // in clump-index order; members named by persistent id
};

class ClumpSystem final : public StepExtension {
 public:
  // Merges the particles with these persistent ids — and, whole, every clump one of them
  // belongs to — into one rigid clump, keeping the total linear and angular momentum
  // (merge_into_clump). Between steps, after World::initialize. The members' clump index is set
  // through World::set_clump (the world then counts them clumped); listed member pairs get
  // PairState::same_clump at once and leave the pair list at the next rebuild (which set_clump
  // requests). Returns the new clump's index.
  // Throws std::invalid_argument (nothing changed) for an empty set, an unknown or repeated id.
  std::int32_t merge(World& world, std::span<const std::uint32_t> particle_ids);

  // What the last merge wrote: members whose clump index it set (new members, and the members
  // of bodies moved into a freed slot) and bodies moved. Work of a merge = the involved bodies.
  struct MergeWork {
    std::size_t members_marked = 0;
    std::size_t bodies_moved = 0;
  };
  const MergeWork& last_merge() const { return last_merge_; }

  std::size_t size() const { return bodies_.size(); }
  std::span<const ClumpBody> bodies() const { return bodies_; }
  const ClumpBody& body(std::size_t c) const { return bodies_.at(c); }
  // Current particle indices of the members of clump c, in body.members order.
  std::span<const std::uint32_t> member_indices(std::size_t c) const { return index_.at(c); }
  double kinetic_energy() const;  // Σ clump_kinetic_energy, J

  ClumpSystemCheckpoint checkpoint() const { return {bodies_}; }
  // Replaces every body (the world must hold the same particles); marks the members' clump
  // index (World::set_clump, where it differs) without moving them. Throws std::invalid_argument for unknown ids.
  void restore(World& world, const ClumpSystemCheckpoint& c);

  // ---- StepExtension ----
  void on_reorder(std::span<const std::uint32_t> old_index) override;
  void after_drift(World& world) override;
  void after_kick(World& world) override;
  bool wrote_force_buffers() const override { return false; }  // no add_forces

 private:
  void mark_members(World& world);
  void remove_slot(World& world, std::int32_t c);  // swap-remove body c (renumbers the moved one)

  std::vector<ClumpBody> bodies_;
  std::vector<std::vector<std::uint32_t>> index_;  // member particle indices, per body
  MergeWork last_merge_;
};

}  // namespace thixodem::dem
