#pragma once
// One state point, everything the model says about it (for `thixodem kinetics point`):
// rest state at t0, the three shear closed forms after t* at γ̇0, the population ODE with and
// without reflocculation over (rest until t0) + (shear γ̇0 for t*), and Eqs 16–17 from exact Eq 12.
#include "kinetics/activation.hpp"
#include "kinetics/bond_stiffness.hpp"
#include "kinetics/parameters.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"

namespace thixodem::kinetics {

struct StatePoint {
  double t0_s = 0.0, tstar_s = 0.0, shear_rate_per_s = 0.0;
  ActivationReport activation;
  double tau_B_s = 0.0;
  RestState rest;                  // at t0
  ShearClosedForm eq12_exact, eq12_printed, eq10;
  PopulationState ode_refloc;      // at t0 + t* (flocculated fraction: ode_refloc.x_f)
  PopulationState ode_norefloc;
  BondStiffness k;                 // from eq12_exact.x_fa
  bool clamped = false;            // any clamp acted (rest, any closed form, ODE negatives)
};

// t0_s ≥ 0, tstar_s ≥ 0, shear ≥ 0 (std::invalid_argument otherwise). ODE options: rtol/atol
// from `options` (reflocculate is set per field).
StatePoint state_point(const KineticParameters& p, double t0_s, double tstar_s,
                       double shear_rate_per_s, const PopulationOptions& options = {});

}  // namespace thixodem::kinetics
