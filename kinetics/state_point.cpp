#include "kinetics/state_point.hpp"

#include <cmath>
#include <stdexcept>

namespace thixodem::kinetics {

StatePoint state_point(const KineticParameters& p, double t0_s, double tstar_s,
                       double shear_rate_per_s, const PopulationOptions& options) {
  const Rates r = derive_rates(p);
  StatePoint s;
  s.t0_s = t0_s;
  s.tstar_s = tstar_s;
  s.shear_rate_per_s = shear_rate_per_s;
  s.activation = activation_report(p);
  s.tau_B_s = r.tau_B_s();
  s.eq12_exact = eq12_exact(r, t0_s, tstar_s, shear_rate_per_s);  // validates the point
  s.eq12_printed = eq12_printed(r, t0_s, tstar_s, shear_rate_per_s);
  s.eq10 = eq10_exponential(r, t0_s, tstar_s, shear_rate_per_s);
  s.rest = rest_state(r, t0_s);

  // The ODE: rest from mixing to t0 (= the closed form at t0, see initial_population_state),
  // then shear at γ̇0 for t*.
  Schedule schedule;
  schedule.t_start_s = t0_s;
  if (tstar_s > 0.0) {
    Segment shear;
    shear.label = "shear";
    shear.duration_s = tstar_s;
    shear.shear_rate_start_per_s = shear_rate_per_s;
    shear.shear_rate_end_per_s = shear_rate_per_s;
    schedule.segments.push_back(shear);
  }
  PopulationOptions o = options;
  o.reflocculate = true;
  PopulationIntegrator with(r, o);
  s.ode_refloc = with.final_state(schedule);
  long negatives = with.last_stats().negative_clamps;
  o.reflocculate = false;
  PopulationIntegrator without(r, o);
  s.ode_norefloc = without.final_state(schedule);
  negatives += without.last_stats().negative_clamps;

  s.k = bond_stiffness_eq16_17(p, s.eq12_exact.x_fa);
  s.clamped = s.rest.clamped || s.eq12_exact.clamped || s.eq12_printed.clamped || s.eq10.clamped ||
              negatives > 0;
  return s;
}

}  // namespace thixodem::kinetics
