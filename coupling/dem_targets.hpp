#pragma once
// What the DEM should look like for a kinetic state, at one coupling macro step:
//   - how many of the DEM's N* particles are clumped / flocculated / dispersed (Eqs 14–15),
//   - the parallel-bond stiffnesses of the flocculated ones (Eqs 16–17),
// and which particles must change class to get there (plan_reclassification).
//
// Data flow: kinetics (population state) → here → dem (bonds, clumps; the world derives the
// particle classes from them, dem::World::class_of_id).
// Nothing here reaches into either engine's internals: it reads the kinetic state and the
// DEM's per-particle class ids and persistent ids, and returns plain data.
#include <cstdint>
#include <span>
#include <vector>

#include "dem/particles.hpp"
#include "kinetics/bond_stiffness.hpp"
#include "kinetics/discrete_classes.hpp"
#include "kinetics/parameters.hpp"
#include "kinetics/population_ode.hpp"

namespace thixodem::coupling {

struct DemTargets {
  kinetics::DiscreteCounts counts;       // Eq 15 for N* = number of DEM particles
  kinetics::BondStiffness bond;          // Eqs 16–17 from x_f (N/m)
};

// Eq 15 with N* = n_particles and Eqs 16–17 with x_fa = state.x_f.
DemTargets dem_targets(const kinetics::KineticParameters& params,
                       const kinetics::PopulationState& state, std::size_t n_particles);

struct ClassChange {
  std::uint32_t id = 0;  // persistent particle id (dem::Particles::id)
  dem::ParticleClass from = dem::ParticleClass::dispersed;
  dem::ParticleClass to = dem::ParticleClass::dispersed;
};

struct ReclassificationPlan {
  std::vector<ClassChange> changes;
  kinetics::DiscreteCounts achieved;  // counts after applying the plan
  // Clumps never split (hydrate bonds are permanent, paper §2.1): when the target asks for
  // fewer clumped particles than there already are, the excess stays clumped and is reported
  // here (the flocculated/dispersed targets then absorb the difference).
  long clumped_excess = 0;
};

// The fewest class changes that reach `target` (counts must sum to class_id.size()):
//  1. clumped particles stay clumped (irreversible);
//  2. new clumped particles are taken from the flocculated ones first, then from the dispersed
//     (hydration draws from flocs — the population ODE's default "flocculated" draw);
//  3. then flocculated ↔ dispersed moves fix the remaining difference.
// Which particle of a class moves is decided by a seeded hash of its persistent id, so a plan
// is reproducible, independent of the engine's current particle order, and spatially unbiased
// (ids follow insertion order, which in a generated packing follows position).
ReclassificationPlan plan_reclassification(std::span<const std::uint8_t> class_id,
                                           std::span<const std::uint32_t> id,
                                           const kinetics::DiscreteCounts& target,
                                           std::uint64_t seed);

}  // namespace thixodem::coupling
