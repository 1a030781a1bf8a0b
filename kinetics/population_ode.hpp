#pragma once
// The population ODE (population_rhs.hpp, audit A4) over a piecewise rest/shear Schedule,
// integrated by CVODE BDF with a dense direct linear solver and the ANALYTIC Jacobian.
//
// * Initial state: at Schedule::t_start_s == 0 the mixing state (x_d = x_d0, x_f = 1 − x_d0,
//   x_h = x_i = 0); at t_start_s > 0 the rest closed form (Eqs 1/3/4, clamped), which the ODE
//   would reproduce by resting from mixing (test P7).
// * At every segment boundary CVODE is re-initialised (CVodeReInit): the shear rate jumps there.
// * Rest segments (γ̇ ≡ 0) and the output times inside them are, by default
//   (PopulationOptions::closed_form_rests), the EXACT solution of the ODE from the segment's
//   start state (rest_segment.hpp) — no CVODE steps — whenever its validity check holds (no
//   hydration saturation inside the segment, flocs not exhausted); otherwise CVODE integrates
//   the segment (counted in stats.closed_form_fallbacks). Opt-in, the same for constant-shear
//   segments with reflocculation and the flocculated draw (PopulationOptions::closed_form_shear,
//   shear_segment.hpp).
// * Output: a sample at t_start, at every requested time inside the schedule, and at every
//   segment end (sorted, duplicates merged).
// * Outputs are projected: x_• < 0 → 0 (counted in stats.negative_clamps, the largest clamped
//   magnitude kept), then the four fractions are renormalised to sum 1 (the largest correction in
//   stats.max_sum_correction; rounding level). The state handed to the next segment is the
//   projected one. (CVODE keeps its own history inside a segment, so only the segment-end
//   projection feeds back; GSL's driver continues from the projected state at every output.)
// * CVODE memory, vectors, matrix and linear solver are created once per PopulationIntegrator
//   and reused by every run() (RAII; every SUNDIALS return code is checked and turned into
//   std::runtime_error naming the call and CVodeGetReturnFlagName).
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "kinetics/parameters.hpp"
#include "kinetics/population_rhs.hpp"
#include "kinetics/rates.hpp"
#include "kinetics/schedule.hpp"

namespace thixodem::kinetics {

struct PopulationOptions {
  bool reflocculate = true;                       // audit convention 4 (default: they do)
  HydrationDraw hydration_draw = HydrationDraw::flocculated;
  double rtol = 1e-8;
  double atol = 1e-14;                            // fractions; audit D8 asks ≤ 1e-14
  long max_steps = 200000;                        // per segment (CVodeSetMaxNumSteps)
  int max_order = 5;                              // BDF order limit
  // Rest segments in closed form where valid (rest_segment.hpp); false: CVODE integrates every
  // segment (the "CVODE only" row of the work–precision table; ODE tests at rest).
  bool closed_form_rests = true;
  // Opt-in: constant-shear segments (with reflocculation and the flocculated draw) in closed form
  // where valid (shear_segment.hpp: Airy functions), CVODE otherwise. With both switches on, a
  // rest/constant-shear schedule needs no CVODE step at all (work–precision row
  // "cvode-bdf+closed-form-shear").
  bool closed_form_shear = false;
};

struct PopulationState {
  double t_s = 0.0;
  double x_h = 0.0;
  double x_d = 1.0;          // all dispersed: Brownian-mobile + inert (Eq 14's N_da / N)
  double x_f = 0.0;
  double x_d_inert = 0.0;    // the inert, shear-dispersed part of x_d (reflocculate = false)
};

// PopulationState ↔ the integrators' state vector y = (x_h, x_d, x_f, x_i) of population_rhs.hpp
// (the reported x_d is y_d + y_i: Eq 14 counts the inert, shear-dispersed pool as dispersed).
inline void to_population_vector(const PopulationState& s, double* y) {
  y[0] = s.x_h;
  y[1] = s.x_d - s.x_d_inert;
  y[2] = s.x_f;
  y[3] = s.x_d_inert;
}
inline PopulationState from_population_vector(const double* y, double t_s) {
  PopulationState s;
  s.t_s = t_s;
  s.x_h = y[0];
  s.x_d = y[1] + y[3];
  s.x_f = y[2];
  s.x_d_inert = y[3];
  return s;
}

struct PopulationSample {
  PopulationState state;
  int segment = -1;                 // index of the segment that ends/contains t (-1: start)
  double shear_rate_per_s = 0.0;    // γ̇ at t (in the segment that contains it)
};

struct PopulationStats {
  long steps = 0;
  long rhs_evals = 0;        // our RHS calls (CVODE: includes none for the Jacobian: analytic)
  long jac_evals = 0;
  long err_test_fails = 0;
  long nonlin_iters = 0;
  long nonlin_conv_fails = 0;
  long lin_setups = 0;
  long reinits = 0;          // CVODE (re-)initialisations: segments integrated numerically
  long closed_form_segments = 0;   // segments solved in closed form (no steps): rests, and
                                   // constant shear with closed_form_shear
  long closed_form_fallbacks = 0;  // segments of such a kind whose closed form was not valid
                                   // (saturation, flocs exhausted, ...) → CVODE
  long negative_clamps = 0;
  double max_negative_clamped = 0.0;  // largest |x| of a clamped negative
  double max_sum_correction = 0.0;    // largest |Σx − 1| removed by the output projection
};

struct PopulationResult {
  std::vector<PopulationSample> samples;
  PopulationStats stats;
  PopulationState final_state() const { return samples.back().state; }
};

class PopulationIntegrator {
 public:
  explicit PopulationIntegrator(const Rates& rates, const PopulationOptions& options = {});
  ~PopulationIntegrator();
  PopulationIntegrator(PopulationIntegrator&&) noexcept;
  PopulationIntegrator& operator=(PopulationIntegrator&&) noexcept;
  PopulationIntegrator(const PopulationIntegrator&) = delete;
  PopulationIntegrator& operator=(const PopulationIntegrator&) = delete;

  void set_rates(const Rates& rates);
  void set_options(const PopulationOptions& options);
  const PopulationOptions& options() const;

  // Integrates the schedule; output_times_s are elapsed times after mixing (s) inside
  // [t_start, t_end] (others: std::invalid_argument). Empty schedule → only the start sample.
  // Segment durations must be > 0 and shear rates ≥ 0 and finite (std::invalid_argument).
  PopulationResult run(const Schedule& schedule, std::span<const double> output_times_s = {});
  // Fast path for repeated predictions: final state only, no allocation after the first call.
  PopulationState final_state(const Schedule& schedule);
  const PopulationStats& last_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Initial state of a schedule (mixing state or clamped rest closed form at t_start_s).
PopulationState initial_population_state(const Rates& rates, double t_start_s);

// One-shot convenience.
PopulationResult integrate_population(const KineticParameters& p, const Schedule& schedule,
                                      const PopulationOptions& options = {},
                                      std::span<const double> output_times_s = {});

}  // namespace thixodem::kinetics
