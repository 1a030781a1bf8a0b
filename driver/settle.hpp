#pragma once
// Settling a freshly filled sample under gravity until it is at rest — a steady-state test, not
// a fixed stage: the DEM steps until the kinetic energy (translational + rotational) falls below
// `kinetic_energy_ratio` × Σ m g r̄ (the work of lifting every particle by `ratio` of a mean
// radius), checked every `check_interval_s` of DEM time once `min_s` has passed, and at most
// `max_s`. The energy scale makes the test independent of the particle count and of the
// density scaling (m × S, g / S: m g unchanged).
#include <cstdint>
#include <functional>

#include "dem/world.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

struct SettleResult {
  double t_s = 0.0;          // DEM time the settling took
  std::uint64_t steps = 0;
  double kinetic_energy_J = 0.0;
  double threshold_J = 0.0;
  bool converged = false;    // the test passed before max_s
  double wall_s = 0.0;       // wall-clock time it took (0 when read from a cache)
};

// Σ m g r̄ of the world's particles (|gravity| of its configuration), J.
double settle_energy_scale(const dem::World& world);

// Settles the initialised `world` in place. `progress(t_s, E_kin_J, threshold_J)` is called at
// every check when set.
SettleResult settle(dem::World& world, const io::SettleSpec& spec, double check_interval_s = 0.01,
                    const std::function<void(double, double, double)>& progress = {});

}  // namespace thixodem::driver
