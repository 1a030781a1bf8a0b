#pragma once
// What every coupled test's sample has besides its walls and its fill (the viscometer's beaker,
// the flow table's cone): the parallel-bond law of the scene, the bond network registered as
// the world's bonded law, the clump system as an extension, and the coupled sample over them
// with the population in its mixing state (driver/coupled_sample.hpp).
#include <memory>

#include "dem/bond_network.hpp"
#include "dem/clump_system.hpp"
#include "dem/world.hpp"
#include "driver/coupled_sample.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

// The parallel-bond law of the scene at flocculated fraction x_f (Eqs 16–17 for the
// stiffnesses, Table 4 strengths and radius coefficient from [bonds]).
dem::BondLaw bond_law_for(const io::CoupledScene& scene, double x_f);
// The kinetics' options of the scene (the shear reading: re-flocculation on for "refloc").
kinetics::PopulationOptions population_options_for(const io::CoupledScene& scene);
// The macro step's options of the scene (kinetics reading, seed, strain-rate fit).
CoupledSampleOptions coupled_sample_options_for(const io::CoupledScene& scene);

// world.initialize() of a freshly filled sample; a setup the engine refuses (a particle outside
// the walls, no finite step) is the scene's fault: io::InputError at `sample`.
void initialize_sample(dem::World& world, const io::CoupledScene& scene);

// The coupling attached to an initialised, settled world. The members refer to each other and
// to the world, so the parts do not move and must not outlive the world.
struct CoupledParts {
  std::unique_ptr<dem::BondNetwork> bonds;
  std::unique_ptr<dem::ClumpSystem> clumps;
  std::unique_ptr<CoupledSample> sample;
};
CoupledParts attach_coupling(dem::World& world, const io::CoupledScene& scene,
                             const CoupledSampleOptions& options);

}  // namespace thixodem::driver
