#pragma once
// Independent numerical cross-checks with GSL:
// (a) gsl_integration QAG (Gauss–Kronrod 61) quadrature of Eq 11's right-hand side, to check
//     the exact closed form of Eq 12;
// (b) a second integrator of the SAME population ODE (population_rhs.hpp) with gsl_odeiv2:
//     msbdf (with the analytic Jacobian), rk8pd, rkf45 — same schedule semantics, outputs and
//     stats as PopulationIntegrator, for cross-checks and work–precision.
#include <span>

#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"
#include "kinetics/schedule.hpp"

namespace thixodem::kinetics {

struct QuadratureResult {
  double x_fa_raw = 0.0;        // x_f(t0) − c ∫_0^t* x_f^rest(t0 + s) ds  (raw, unclamped)
  double integral = 0.0;        // ∫_0^t* x_f^rest(t0 + s) ds, s
  double abs_error_estimate = 0.0;
  long intervals = 0;
  long evaluations = 0;
  bool roundoff_limited = false; // QAG stopped at GSL_EROUND: the result is at roundoff level
};

// QAG (Gauss–Kronrod 61) on [0, t*], epsabs/epsrel (on the integral, in s) as given; throws
// std::runtime_error on a GSL error other than GSL_EROUND (accepted and flagged: the requested
// accuracy is below what double rounding allows, so the result is as good as it gets).
QuadratureResult eq11_quadrature(const Rates& r, double t0_s, double tstar_s,
                                 double shear_rate_per_s, double epsabs = 1e-14,
                                 double epsrel = 1e-13);

enum class GslMethod { msbdf, rk8pd, rkf45 };
const char* gsl_method_name(GslMethod m);  // "gsl-msbdf", "gsl-rk8pd", "gsl-rkf45"

// Same contract as PopulationIntegrator::run (initial state, re-start at each segment boundary,
// outputs, clamps). Stats: steps (evolve count), err_test_fails (failed steps), rhs/jac evals
// counted in the callbacks; nonlinear counters stay 0. rtol/atol/max_steps from options.
// options.closed_form_rests is IGNORED: GSL integrates every segment, rests included, so that it
// stays an independent check of the ODE (and of CVODE's closed-form rests).
PopulationResult integrate_population_gsl(const Rates& rates, const Schedule& schedule,
                                          const PopulationOptions& options, GslMethod method,
                                          std::span<const double> output_times_s = {});

}  // namespace thixodem::kinetics
