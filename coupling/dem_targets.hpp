#pragma once
// What the DEM should look like for a kinetic state, at one coupling macro step:
//   - how many of the DEM's N* particles are clumped / flocculated / dispersed (Eqs 14–15),
//   - the parallel-bond stiffnesses of the flocculated ones (Eqs 16–17),
// (which bonds and clumps realise the counts: coupling/topology_planner.hpp).
//
// Data flow: kinetics (population state) → here → dem (bonds, clumps; the world derives the
// particle classes from them, dem::World::class_of_id).
// Nothing here reaches into either engine's internals: it reads the kinetic state and returns
// plain data.
#include <cstddef>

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

}  // namespace thixodem::coupling
