#pragma once
// The law of the bonded pairs (PairState::bonded), registered with the world
// (World::set_bonded_law): the interface through which the engine core evaluates bonds without
// knowing what a bond is. LAMMPS's shape: one force law behind a small interface, the engine
// calling it once per step.
//
// Per step the contact pass makes ONE virtual call, begin_contact_pass(), before it runs. The
// law does its bookkeeping there (after a rebuild: bonds that ended for other reasons than
// their strength, storage re-sorted into list order) and returns a BondedPass: the range
// kernel of the pass instantiated with the law's compile-time policy
// (dem/contact_pass_kernel.hpp bonded_range_kernel<Policy>, the policy concept in
// dem/pair_laws.hpp) and a pointer to that policy's state for this step. Every bonded list
// entry, touching or not, then gets the viscous contact while it touches plus the policy's
// apply() — inlined into the loop, no call per contact. kernel == nullptr (nothing bonded now)
// runs the plain pass.
//
// A bonded law is also a StepExtension: its hooks (on_reorder, end_of_step for the breaks it
// queued in the pass, critical_time_step, elastic_energy) run with the other extensions', in
// the order of registration. The list entry's law_slot indexes the law's own storage
// (dem/pair_list.hpp); World::set_pair_state marks and unmarks pairs.
#include "dem/contact_pass_kernel.hpp"
#include "dem/step_extension.hpp"

namespace thixodem::dem {

class World;

// The contact pass of one step with a bonded law: the range kernel and its policy state.
struct BondedPass {
  RangeKernel kernel = nullptr;  // nullptr: no bonded pair to evaluate, the plain pass runs
  const void* policy = nullptr;  // what `kernel` casts back to its policy, valid for this pass
};

class BondedLaw : public StepExtension {
 public:
  // Called by the contact pass before it runs, once per step (and once by World::initialize
  // for the loads at t = 0, with a zero increment). `buffers`: the pass's force buffers, one
  // per thread range (a policy that queues per buffer sizes its queues here).
  virtual BondedPass begin_contact_pass(World& world, int buffers) = 0;
  // The bonds write their loads inside the contact pass, into the range's own buffer.
  bool wrote_force_buffers() const override { return false; }
};

}  // namespace thixodem::dem
