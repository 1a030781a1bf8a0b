#include "kinetics/gsl_crosscheck.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_odeiv2.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "kinetics/rest_state.hpp"
#include "kinetics/schedule_walk.hpp"
#include "kinetics/shear_closed_forms.hpp"

namespace thixodem::kinetics {

namespace {

void check_gsl(int status, const char* call) {
  if (status != GSL_SUCCESS)
    throw std::runtime_error(std::string("GSL: ") + call + " failed: " + gsl_strerror(status));
}

// GSL's default error handler aborts the program; switch it off for the scope of a call so that
// every failure comes back as a status code (checked above).
struct GslErrorHandlerOff {
  gsl_error_handler_t* previous = gsl_set_error_handler_off();
  ~GslErrorHandlerOff() { gsl_set_error_handler(previous); }
};

// ---- (a) quadrature of Eq 11's right-hand side ----
struct QuadData {
  const Rates* rates;
  double t0_s;
  long evaluations;
};

double rest_floc(double s, void* params) {
  auto* q = static_cast<QuadData*>(params);
  ++q->evaluations;
  return x_f_eq4(*q->rates, q->t0_s + s);
}

// ---- (b) the population ODE, GSL callbacks on the shared RHS/Jacobian ----
int population_rhs_gsl(double t, const double y[], double f[], void* params) {
  auto* d = static_cast<PopulationRhsData*>(params);
  ++d->rhs_evals;
  population_rhs(*d, t, y, f);
  for (int i = 0; i < population_dim; ++i)
    if (!std::isfinite(f[i])) return GSL_EBADFUNC;
  return GSL_SUCCESS;
}

int population_jac_gsl(double t, const double y[], double* dfdy, double dfdt[], void* params) {
  auto* d = static_cast<PopulationRhsData*>(params);
  ++d->jac_evals;
  population_jacobian(*d, t, y, dfdy);  // GSL wants row-major dfdy[i*dim + j], as we do
  // ∂f/∂t: the shear rate may vary inside a segment; central difference of c(t) times ∂f/∂c.
  const double h = 1e-6 * std::max(1.0, std::fabs(t));
  const double dc = (shear_c_per_s(*d, t + h) - shear_c_per_s(*d, t - h)) / (2.0 * h);
  const double x_f = std::max(y[2], 0.0);
  const double r = d->reflocculate ? 1.0 : 0.0;
  dfdt[0] = 0.0;
  dfdt[1] = r * dc * x_f;
  dfdt[2] = -dc * x_f;
  dfdt[3] = (1.0 - r) * dc * x_f;
  return GSL_SUCCESS;
}

const gsl_odeiv2_step_type* step_type(GslMethod m) {
  switch (m) {
    case GslMethod::msbdf: return gsl_odeiv2_step_msbdf;
    case GslMethod::rk8pd: return gsl_odeiv2_step_rk8pd;
    case GslMethod::rkf45: return gsl_odeiv2_step_rkf45;
  }
  return gsl_odeiv2_step_msbdf;
}

struct DriverDeleter {
  void operator()(gsl_odeiv2_driver* d) const { gsl_odeiv2_driver_free(d); }
};

}  // namespace

QuadratureResult eq11_quadrature(const Rates& r, double t0_s, double tstar_s,
                                 double shear_rate_per_s, double epsabs, double epsrel) {
  if (!(t0_s >= 0.0 && tstar_s >= 0.0 && shear_rate_per_s >= 0.0))
    throw std::invalid_argument("eq11_quadrature: t0_s, tstar_s, shear_rate_per_s must be >= 0");
  QuadratureResult q;
  const double x0 = x_f_eq4(r, t0_s);
  if (tstar_s == 0.0) {
    q.x_fa_raw = x0;
    return q;
  }
  GslErrorHandlerOff handler_off;
  constexpr std::size_t limit = 1000;
  std::unique_ptr<gsl_integration_workspace, void (*)(gsl_integration_workspace*)> ws(
      gsl_integration_workspace_alloc(limit), gsl_integration_workspace_free);
  if (!ws) throw std::runtime_error("GSL: gsl_integration_workspace_alloc failed");
  QuadData data{&r, t0_s, 0};
  gsl_function F;
  F.function = rest_floc;
  F.params = &data;
  double result = 0.0, abserr = 0.0;
  const int status = gsl_integration_qag(&F, 0.0, tstar_s, epsabs, epsrel, limit,
                                         GSL_INTEG_GAUSS61, ws.get(), &result, &abserr);
  if (status == GSL_EROUND)
    q.roundoff_limited = true;
  else
    check_gsl(status, "gsl_integration_qag");
  q.integral = result;
  q.abs_error_estimate = abserr * r.c_per_s(shear_rate_per_s);
  q.x_fa_raw = x0 - r.c_per_s(shear_rate_per_s) * result;
  q.intervals = static_cast<long>(ws->size);
  q.evaluations = data.evaluations;
  return q;
}

const char* gsl_method_name(GslMethod m) {
  switch (m) {
    case GslMethod::msbdf: return "gsl-msbdf";
    case GslMethod::rk8pd: return "gsl-rk8pd";
    case GslMethod::rkf45: return "gsl-rkf45";
  }
  return "gsl-?";
}

PopulationResult integrate_population_gsl(const Rates& rates, const Schedule& schedule,
                                          const PopulationOptions& options, GslMethod method,
                                          std::span<const double> output_times_s) {
  detail::validate_schedule(schedule, output_times_s, rates.kappa_over_cos);
  const std::vector<double> outputs = detail::sorted_outputs(output_times_s);
  GslErrorHandlerOff handler_off;

  PopulationRhsData data;
  data.beta_per_s = rates.beta_per_s;
  data.aN_per_s = rates.aN_per_s;
  data.kappa_over_cos = rates.kappa_over_cos;
  data.reflocculate = options.reflocculate;
  data.proportional_draw = options.hydration_draw == HydrationDraw::proportional;

  gsl_odeiv2_system sys{population_rhs_gsl, population_jac_gsl, population_dim, &data};
  // Initial trial step (s) at every segment start; the error control adapts it at once.
  const double h0 = 1e-6;
  std::unique_ptr<gsl_odeiv2_driver, DriverDeleter> driver(
      gsl_odeiv2_driver_alloc_y_new(&sys, step_type(method), h0, options.atol, options.rtol));
  if (!driver) throw std::runtime_error("GSL: gsl_odeiv2_driver_alloc_y_new failed");
  check_gsl(gsl_odeiv2_driver_set_nmax(driver.get(), static_cast<unsigned long>(options.max_steps)),
            "gsl_odeiv2_driver_set_nmax");

  PopulationResult result;
  double y[population_dim];
  to_population_vector(initial_population_state(rates, schedule.t_start_s), y);
  double t = schedule.t_start_s;
  auto restart = [&](double t0, double /*t_stop*/) {
    // A new segment: discard the step history (the shear rate is discontinuous here).
    result.stats.steps += static_cast<long>(driver->e->count);
    result.stats.err_test_fails += static_cast<long>(driver->e->failed_steps);
    check_gsl(gsl_odeiv2_driver_reset(driver.get()), "gsl_odeiv2_driver_reset");
    check_gsl(gsl_odeiv2_driver_reset_hstart(driver.get(), h0), "gsl_odeiv2_driver_reset_hstart");
    ++result.stats.reinits;
    t = t0;
  };
  auto advance = [&](double tout) {
    check_gsl(gsl_odeiv2_driver_apply(driver.get(), &t, tout, y), "gsl_odeiv2_driver_apply");
  };
  detail::walk_schedule(schedule, outputs, y, result.stats, data, restart, advance,
                        [&](const PopulationSample& s) { result.samples.push_back(s); });
  result.stats.steps += static_cast<long>(driver->e->count);
  result.stats.err_test_fails += static_cast<long>(driver->e->failed_steps);
  result.stats.rhs_evals = data.rhs_evals;
  result.stats.jac_evals = data.jac_evals;
  return result;
}

}  // namespace thixodem::kinetics
