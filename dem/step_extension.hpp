#pragma once
// The seam through which bonds and clumps, and the coupling layer, take part in a
// time step without the engine knowing them. One virtual call per hook per STEP (never per
// contact): a hook that loops over thousands of bonds does so inside its own, inlined code.
//
// Order inside World::step() (dt = Δt, see dem/integrator.hpp):
//   1. free particles: v += ½Δt F/m, ω += ½Δt T/I, x += Δt v        (clump members skipped)
//   2. walls move to t + Δt
//   3. after_drift(world)        — clump bodies kick + drift and place their members
//                                   (Particles::x, v, omega of every member)
//   4. neighbour lists rebuilt if stale (on_reorder(old_index) if particles were renumbered;
//      lost_pairs() then lists state-carrying pairs that fell out of reach)
//   5. contact pass: every listed pair and wall contact, force/torque into per-thread buffers;
//      the bonded pairs get the registered bonded law (dem/bonded_law.hpp: its
//      begin_contact_pass is called first, its policy is inlined into the pass)
//   6. add_forces(world, buffers) — loads of the extension's own (thread-safe: write to
//                                   buffers.force[thread]/torque[thread] of your thread only)
//   7. reduction: Particles::force/torque = Σ buffers + m g;  free particles
//      v += ½Δt F/m, ω += ½Δt T/I;  NaN/Inf check
//   8. after_kick(world)          — clump bodies gather member loads and kick, set member v, ω
//   9. end_of_step(world)         — apply queued topology changes (the bond breaks queued in
//                                   the pass); merges and bond creation happen between steps
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "dem/vec3.hpp"

namespace thixodem::dem {

class World;

// Per-thread force and torque accumulators of the contact pass (index = particle index).
// Entries 0 .. N−1 are the particles'; a buffer may be longer (the World keeps its range's
// ghost loads past the end): extensions write only particle entries.
struct ForceBuffers {
  std::vector<std::vector<Vec3>> force;   // [thread][particle (+ ghost tail)], N
  std::vector<std::vector<Vec3>> torque;  // [thread][particle (+ ghost tail)], N·m about the centre
  int threads() const { return static_cast<int>(force.size()); }
};

class StepExtension {
 public:
  virtual ~StepExtension() = default;
  // Smallest stable time step the extension's own springs need (bond stiffness, …), s.
  virtual double critical_time_step(const World& /*world*/) const {
    return std::numeric_limits<double>::infinity();
  }
  // Elastic energy stored in the extension's own springs (parallel bonds), J: World::energies()
  // reports it, so that an energy balance of a bonded packing closes.
  virtual double elastic_energy(const World& /*world*/) const { return 0.0; }
  // Particles were renumbered: new index k holds the particle that was at old_index[k].
  virtual void on_reorder(std::span<const std::uint32_t> /*old_index*/) {}
  virtual void after_drift(World& /*world*/) {}
  virtual void add_forces(World& /*world*/, ForceBuffers& /*buffers*/) {}
  // Whether the last add_forces wrote into the thread buffers. The reduction then sums every
  // buffer for every particle; when no extension did, it reads only each particle's own
  // range's buffer (the contact pass leaves all loads there). Say false only when true.
  virtual bool wrote_force_buffers() const { return true; }
  virtual void after_kick(World& /*world*/) {}
  virtual void end_of_step(World& /*world*/) {}
};

}  // namespace thixodem::dem
