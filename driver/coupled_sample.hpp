#pragma once
// One sample of mortar, kinetics and DEM together: the macro step of the coupled run (the
// design's loop, docs/COUPLING.md). At each macro step of DEM time Δt_M:
//   1. the DEM steps Δt_M (the caller samples the rotor torque in between: step_dem());
//   2. shear rate ← DEM: the sample mean of the local strain rate over the step
//      (coupling/strain_rate.hpp), from the positions at its start and end;
//   3. kinetics: the population state advances by the physical time the step stands for at
//      that shear rate (kinetics::PopulationIntegrator::advance);
//   4. reclassification: Eq 15's targets (coupling/dem_targets.hpp) realised as bonds made and
//      deleted and clumps merged (coupling/topology_planner.hpp), from the DEM's actual state,
//      with the conservation of particle count, mass and momentum checked;
//   5. stiffness: k_nt, k_st of Eqs 16–17 on every bond, the time step re-checked.
// A rest is step 3 alone with γ̇ = 0 (the DEM is frozen: no steps on a sample that does not
// move), then 4 and 5 with the local shear zero.
//
// Everything a macro step did is returned as a MacroRecord (one time-series row).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "coupling/strain_rate.hpp"
#include "dem/bond_network.hpp"
#include "dem/clump_system.hpp"
#include "dem/world.hpp"
#include "kinetics/parameters.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::driver {

struct MacroRecord {
  // when
  double t_s = 0.0;          // physical time since mixing (the kinetics' clock)
  double t_dem_s = 0.0;      // the DEM's clock
  double dem_window_s = 0.0; // DEM time of this macro step (0 for a rest)
  double physical_s = 0.0;   // physical time this record advanced the kinetics by
  // shear rate
  double shear_rate_dem_per_s = 0.0;  // sample mean (the kinetics' input)
  double shear_rate_p90_per_s = 0.0;
  std::size_t strain_not_fitted = 0;
  double shear_rate_kinetics_per_s = 0.0;  // what the kinetics were given (0 at rest)
  // kinetics
  double x_h = 0.0, x_d = 0.0, x_f = 0.0;
  long kinetics_negative_clamps = 0;
  // Eq 15 targets and the DEM's counts after the reclassification
  long target_clumped = 0, target_flocculated = 0, target_dispersed = 0;
  long clumped = 0, flocculated = 0, dispersed = 0;
  long clumped_excess = 0, unmet_flocculated = 0;
  // topology
  std::size_t bonds = 0, clumps = 0;
  std::size_t bonds_made = 0, bonds_deleted = 0, bonds_broken_by_stress = 0;
  std::size_t dispersed_by_stress = 0;  // particles the stress breaks left holding no bond
  std::size_t bonds_refused = 0, clump_merges = 0;
  // Eqs 16–17 and the time step
  double k_nt_N_per_m = 0.0, k_st_N_per_m = 0.0;
  double dt_s = 0.0, dt_ratio = 0.0;
};

struct CoupledSampleOptions {
  kinetics::PopulationOptions ode;
  coupling::StrainRateOptions strain;
  std::uint64_t seed = 1;
  // Pairs whose surfaces are at most this fraction of the smaller radius apart count as in
  // contact for bonding and clumping (coupling/topology_planner.hpp rule 0): a DEM particle
  // stands for many cement grains, whose flocs bridge a gap that is small against its radius;
  // without it, the rattlers of a settled packing (resting on neighbours without touching
  // them at this instant) could never be flocculated.
  double bond_gap_factor = 0.25;
  // When set, the kinetics take this shear rate instead of the DEM's (the loop's test against
  // `thixodem kinetics`: the same integration, bit for bit).
  std::optional<double> fixed_shear_rate_per_s;
};

// The bookkeeping that must survive a restart (with the world, bonds, clumps).
struct CoupledSampleState {
  kinetics::PopulationState population;
  std::uint64_t macro_steps = 0;
};

class CoupledSample {
 public:
  // `world` must be initialised with `bonds` registered as its bonded law and `clumps` as an
  // extension; the population starts from `start` (the mixing state for a fresh sample).
  CoupledSample(dem::World& world, dem::BondNetwork& bonds, dem::ClumpSystem& clumps,
                const kinetics::KineticParameters& params, const CoupledSampleOptions& options,
                const kinetics::PopulationState& start);

  // The DEM's share of a macro step: `steps` steps (the caller records torques between calls).
  void begin_macro_step();                 // remembers the positions at the start
  void step_dem(std::uint64_t steps);
  // Ends the macro step begun by begin_macro_step: shear rate, kinetics over `physical_s` of
  // physical time (0: none — a level whose physical duration is used up), reclassification,
  // stiffness. `rate_scale` multiplies the measured strain rates (mean, p90, local) before
  // anything reads them: the level's speed over the DEM's when the DEM shears a slow level
  // faster to the same strain (docs/COUPLING.md §4); 1 otherwise.
  MacroRecord end_macro_step(double physical_s, double rate_scale = 1.0);
  // A rest of `physical_s` with the DEM frozen, then the reclassification and stiffness.
  MacroRecord rest(double physical_s);
  // Kinetics only over `physical_s` at `shear_rate_per_s` (the rest of a speed level whose DEM
  // window ended early), then the reclassification and stiffness with the last local shear.
  MacroRecord advance_kinetics(double physical_s, double shear_rate_per_s);
  // The reclassification and stiffness for the current population (no time passes): used once
  // at the start of a test.
  MacroRecord reclassify_now();

  const kinetics::PopulationState& population() const { return state_.population; }
  const CoupledSampleState& state() const { return state_; }
  // A restart: the bookkeeping and the last local shear rates (by persistent id) of the run.
  void restore(const CoupledSampleState& s, const std::vector<double>& local_shear_by_id);
  // How step_dem steps the world (default: World::advance); a run session's advance_to takes
  // its place so that the session writes rows and checkpoints and sees faults.
  void set_stepper(std::function<void(std::uint64_t)> stepper) { stepper_ = std::move(stepper); }
  const std::vector<double>& local_shear_by_id() const { return local_shear_; }
  const kinetics::KineticParameters& parameters() const { return params_; }
  dem::World& world() { return world_; }
  const dem::World& world() const { return world_; }
  dem::BondNetwork& bonds() { return bonds_; }
  dem::ClumpSystem& clumps() { return clumps_; }

 private:
  void apply_topology(MacroRecord& r);
  void fill_counts(MacroRecord& r) const;
  void kinetics_advance(double physical_s, double shear_rate_per_s, MacroRecord& r);

  dem::World& world_;
  dem::BondNetwork& bonds_;
  dem::ClumpSystem& clumps_;
  kinetics::KineticParameters params_;
  CoupledSampleOptions options_;
  kinetics::PopulationIntegrator integrator_;
  CoupledSampleState state_;
  std::vector<dem::Vec3> x_begin_, x_end_;  // by persistent id
  std::vector<double> radius_, mass_;        // by persistent id
  std::vector<double> local_shear_;          // by persistent id, last measured (0 at rest)
  double t_dem_begin_ = 0.0;
  std::function<void(std::uint64_t)> stepper_;
};

// Thrown when a reclassification would not conserve what it must (a bug, never bad input).
class ConservationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace thixodem::driver
