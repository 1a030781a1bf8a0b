#include "coupling/dem_targets.hpp"

namespace thixodem::coupling {
DemTargets dem_targets(const kinetics::KineticParameters& params,
                       const kinetics::PopulationState& state, std::size_t n_particles) {
  DemTargets t;
  t.counts = kinetics::discrete_counts_eq15(static_cast<long>(n_particles), state.x_h, state.x_f,
                                            state.x_d);
  t.bond = kinetics::bond_stiffness_eq16_17(params, state.x_f);
  return t;
}

}  // namespace thixodem::coupling
