#pragma once
// The population ODE (population_rhs.hpp, audit A4) over a piecewise rest/shear Schedule,
// integrated by CVODE BDF with a dense direct linear solver and the ANALYTIC Jacobian.
//
// * Initial state: run(schedule) starts at Schedule::t_start_s == 0 from the mixing state
//   (x_d = x_d0, x_f = 1 − x_d0, x_h = x_i = 0), at t_start_s > 0 from the rest closed form
//   (Eqs 1/3/4, clamped), which the ODE would reproduce by resting from mixing (test P7);
//   run(start, schedule) starts from any given PopulationState (validate_population_state).
// * At every segment boundary CVODE is re-initialised (CVodeReInit): the shear rate jumps there.
//   The next segment starts from the PopulationState reported at the boundary, loaded and
//   projected exactly as run(start, ...) loads a given start: a boundary is a restart from the
//   stored state, nothing else crosses it.
// * advance(from, Δt, γ̇): one macro step of a coupled kinetics ↔ DEM run — the state Δt after
//   `from` at the constant shear rate γ̇. It is run(from, one segment of Δt at γ̇) (same
//   closed-form rest when γ̇ = 0 and closed_form_rests, same CVODE path otherwise, same
//   projection), and self-contained: CVODE is re-initialised in every call, so the state alone
//   continues a run. Hence a chain of advance calls is bit-identical to run() over the schedule
//   with the same segment boundaries (tested), and agrees with one long segment at the same γ̇
//   within the BDF global error (docs/KINETICS.md "Continuing from a state"). No allocation per
//   call after the first; per-call stats (clamps included) in PopulationStep.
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
//   stats.max_sum_correction; rounding level). (CVODE keeps its own history inside a segment, so
//   only the segment-end projection feeds back; GSL's driver continues from the projected state
//   at every output.)
// * CVODE memory, vectors, matrix and linear solver are created once per PopulationIntegrator
//   and reused by every run() / advance() (RAII; every SUNDIALS return code is checked and turned
//   into std::runtime_error naming the call and CVodeGetReturnFlagName).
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
  long solver_warnings = 0;  // CVODE warnings (e.g. "t + h = t"), counted instead of printed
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

// What one advance() call did: the state reached and the statistics of THIS call only (steps,
// re-initialisation or closed-form segment, clamps of the start and the end projection).
struct PopulationStep {
  PopulationState state;
  PopulationStats stats;
};

// A state a run may start from: t_s finite and ≥ 0; x_h, x_d, x_f, x_d_inert finite and ≥ 0;
// x_d_inert ≤ x_d (it is the inert part of x_d); |x_h + x_d + x_f − 1| ≤
// population_state_sum_tolerance. Throws std::invalid_argument naming the field and the value.
// The integrators' outputs always pass (projected: sum 1 to a few 1e-16).
inline constexpr double population_state_sum_tolerance = 1e-12;
void validate_population_state(const PopulationState& s);

struct PopulationResult {
  std::vector<PopulationSample> samples;
  PopulationStats stats;
  PopulationState final_state() const { return samples.back().state; }
};

class PopulationIntegrator {
 public:
  // Rates outside the numerical domain (aN ≤ 1e3 1/s, β ≤ 1 1/s) → std::invalid_argument.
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
  // Segment durations must be > 0 and advance t, shear rates ≥ 0 and finite, and the schedule
  // inside the numerical domain (numerical_domain.hpp: c = κγ̇/cos θ_cm0 ≤ 100 1/s, t ≤ 1e7 s);
  // otherwise std::invalid_argument. A numerical failure (CVODE, or a state the projection
  // would have to correct beyond rounding) is a std::runtime_error naming the segment, its
  // shear rate, the rates and the tolerances, with CVODE's own message.
  PopulationResult run(const Schedule& schedule, std::span<const double> output_times_s = {});
  // The same from a given state: schedule.t_start_s must equal start.t_s, start must pass
  // validate_population_state (std::invalid_argument otherwise). The start sample is the
  // projected start state.
  PopulationResult run(const PopulationState& start, const Schedule& schedule,
                       std::span<const double> output_times_s = {});
  // One macro step: the state dt_s after `from` (t = from.t_s + dt_s) at the constant shear
  // rate shear_rate_per_s — bit-identical to run(from, {one segment of dt_s at that rate})
  // .final_state(), with that run's stats. std::invalid_argument when dt_s is not finite and
  // > 0 or too small to advance from.t_s in double precision, when the shear rate is not finite
  // and ≥ 0, or when `from` fails validate_population_state; std::runtime_error when CVODE fails.
  // No allocation after the first call.
  PopulationStep advance(const PopulationState& from, double dt_s, double shear_rate_per_s);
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
