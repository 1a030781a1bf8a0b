#pragma once
// Work–precision of the population ODE integrators on a 10-segment rest/shear schedule
// (`thixodem bench kinetics`): for each rtol, the error against a reference, the wall time per
// prediction (5 batches of ≥ min_seconds_per_point/5 each; the fastest batch's mean, so that
// other processes on the machine do not inflate it) and the thread CPU time per prediction
// (same batches; robust when the machine is shared), RHS and Jacobian evaluations; for CVODE
// (reused PopulationIntegrator) with the closed-form rest segments (default), without them, and
// with the closed-form constant-shear segments too, and for the GSL integrators (which always
// integrate every segment); plus the closed forms' cost.
//
// Reference: the schedule with reflocculation has no closed form. It is CVODE at rtol 1e-13
// cross-checked against GSL rk8pd at 1e-13 (their difference is reported: reference_spread).
// The schedule starts at mixing with a 300 s rest, so its first sample has an EXACT reference
// (Eqs 1/3/4): error_vs_exact_rest is the error there.
#include <string>
#include <vector>

#include "kinetics/parameters.hpp"
#include "kinetics/schedule.hpp"

namespace thixodem::kinetics {

// 300 s rest from mixing, then the viscometer protocol of §3.3: 0.5, 1, 2.5, 5, 10, 5, 2.5, 1,
// 0.5 rpm, 30 s each, γ̇ = 2ω (audit B4 assumption) → 10 segments, 570 s.
Schedule default_work_precision_schedule();

struct WorkPrecisionOptions {
  std::vector<double> rtols{1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12};
  double atol_factor = 1e-6;           // atol = max(rtol · atol_factor, 1e-16)
  bool include_gsl = true;             // gsl-msbdf, gsl-rk8pd, gsl-rkf45
  double min_seconds_per_point = 0.02; // repeat each prediction for at least this long
  int min_repeats = 3;
  double reference_rtol = 1e-13;
};

struct WorkPrecisionRow {
  std::string method;          // "cvode-bdf" (closed-form rests on, the default),
                               // "cvode-bdf-ode-rests" (CVODE integrates every segment),
                               // "cvode-bdf+closed-form-shear" (rests and constant shear in
                               // closed form: no CVODE step on this schedule),
                               // "gsl-msbdf", "gsl-rk8pd", "gsl-rkf45",
                               // "closed-form rest (Eqs 1/3/4)", "closed-form rest segment",
                               // "closed-form shear segment",
                               // "closed-form eq12-exact", ...
  double rtol = 0.0;           // 0 for closed forms
  double atol = 0.0;
  double max_error = 0.0;      // max over segment ends of max(|Δx_h|,|Δx_d|,|Δx_f|) vs reference
  double error_vs_exact_rest = 0.0;  // at the end of the first (rest-from-mixing) segment
  double us_per_prediction = 0.0;      // wall clock, fastest batch
  long repeats = 0;
  long steps = 0, rhs_evals = 0, jac_evals = 0, err_test_fails = 0;
  double cpu_us_per_prediction = 0.0;  // thread CPU time, fastest batch
  long closed_form_segments = 0;       // segments solved in closed form (CVODE rows)
};

struct WorkPrecisionReport {
  std::string schedule_description;
  std::string reference_description;
  double reference_spread = 0.0;       // max |CVODE(1e-13) − rk8pd(1e-13)| at segment ends
  double reference_error_vs_exact_rest = 0.0;
  std::vector<WorkPrecisionRow> rows;
};

WorkPrecisionReport measure_work_precision(const KineticParameters& p, const Schedule& schedule,
                                           const WorkPrecisionOptions& options = {});

}  // namespace thixodem::kinetics
