#include "kinetics/population_ode.hpp"

#include <sundials/sundials_nvector.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "kinetics/cvode_handle.hpp"
#include "kinetics/numerical_domain.hpp"
#include "kinetics/rest_segment.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/schedule_walk.hpp"
#include "kinetics/shear_segment.hpp"

namespace thixodem::kinetics {

namespace {

// CVODE callbacks: plain functions on the user data (SUNDIALS-example style).
int population_rhs_cvode(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* d = static_cast<PopulationRhsData*>(user_data);
  ++d->rhs_evals;
  const double* yv = N_VGetArrayPointer(y);
  double* f = N_VGetArrayPointer(ydot);
  population_rhs(*d, t, yv, f);
  for (int i = 0; i < population_dim; ++i)
    if (!std::isfinite(f[i])) return -1;  // unrecoverable: CVode returns CV_RHSFUNC_FAIL
  return 0;
}

int population_jac_cvode(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix J, void* user_data,
                         N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
  auto* d = static_cast<PopulationRhsData*>(user_data);
  ++d->jac_evals;
  double Jr[population_dim * population_dim];
  population_jacobian(*d, t, N_VGetArrayPointer(y), Jr);
  for (int i = 0; i < population_dim; ++i)
    for (int j = 0; j < population_dim; ++j) SM_ELEMENT_D(J, i, j) = Jr[i * population_dim + j];
  return 0;
}

void check_options(const PopulationOptions& o) {
  if (!(o.rtol > 0.0 && o.rtol < 1.0)) throw std::invalid_argument("rtol: must be in (0, 1)");
  if (!(o.atol > 0.0)) throw std::invalid_argument("atol: must be > 0");
  if (o.max_steps <= 0) throw std::invalid_argument("max_steps: must be > 0");
  if (o.max_order < 1 || o.max_order > 5) throw std::invalid_argument("max_order: must be 1..5");
}

// x in its shortest round-trip form, or with `digits` significant digits (messages are built
// only on failure).
std::string num(double x, int digits = 0) {
  char buf[40];
  if (digits > 0) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    return buf;
  }
  const auto end = std::to_chars(buf, buf + sizeof buf, x).ptr;
  return std::string(buf, end);
}

// The rates inside the numerical domain (numerical_domain.hpp).
void check_rates(const Rates& r) {
  namespace dom = domain;
  const struct {
    const char* key;
    double value, max;
    const char* unit;
  } rates[] = {{"aN_per_s", r.aN_per_s, dom::max_brownian_rate_per_s, " 1/s"},
               {"beta_per_s", r.beta_per_s, dom::max_hydration_rate_per_s, " 1/s"},
               {"kappa_over_cos", r.kappa_over_cos, dom::max_kappa / dom::min_cos_theta_cm0, ""}};
  for (const auto& k : rates)
    if (!(std::isfinite(k.value) && k.value >= 0.0 && k.value <= k.max))
      throw std::invalid_argument(std::string("rates ") + k.key + ": must be in [0, " +
                                  num(k.max, 6) + "]" + k.unit +
                                  ", the verified numerical domain (got " + num(k.value, 6) + ")");
  if (!(std::isfinite(r.x_d0) && r.x_d0 >= 0.0 && r.x_d0 <= 1.0))
    throw std::invalid_argument("rates x_d0: must be a fraction in [0, 1] (got " + num(r.x_d0, 6) + ")");
}

void add(PopulationStats& s, const detail::CvodeCounters& c) {
  s.steps += c.steps;
  s.solver_warnings += c.warnings;
  s.err_test_fails += c.err_test_fails;
  s.nonlin_iters += c.nonlin_iters;
  s.nonlin_conv_fails += c.nonlin_conv_fails;
  s.lin_setups += c.lin_setups;
}

}  // namespace

PopulationState initial_population_state(const Rates& rates, double t_start_s) {
  PopulationState s;
  s.t_s = t_start_s;
  if (t_start_s == 0.0) {
    s.x_h = 0.0;
    s.x_d = rates.x_d0;
    s.x_f = 1.0 - rates.x_d0;
  } else {
    const RestState r = rest_state(rates, t_start_s);
    s.x_h = r.x_h;
    s.x_d = r.x_d;
    s.x_f = r.x_f;
  }
  s.x_d_inert = 0.0;
  return s;
}

void validate_population_state(const PopulationState& s) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("population state " + what);
  };
  if (!(std::isfinite(s.t_s) && s.t_s >= 0.0))
    fail("t_s: must be finite and >= 0 s (got " + num(s.t_s) + ")");
  const struct {
    const char* key;
    double value;
  } fractions[] = {{"x_h", s.x_h}, {"x_d", s.x_d}, {"x_f", s.x_f}, {"x_d_inert", s.x_d_inert}};
  for (const auto& f : fractions)
    if (!(std::isfinite(f.value) && f.value >= 0.0))
      fail(std::string(f.key) + ": must be a finite fraction >= 0 (got " + num(f.value) + ")");
  if (!(s.x_d_inert <= s.x_d))
    fail("x_d_inert: the inert part of x_d cannot exceed x_d (got x_d_inert = " +
         num(s.x_d_inert) + ", x_d = " + num(s.x_d) + ")");
  const double sum = s.x_h + s.x_d + s.x_f;
  if (!(std::fabs(sum - 1.0) <= population_state_sum_tolerance))
    fail("x_h + x_d + x_f: must sum to 1 within " + num(population_state_sum_tolerance, 3) +
         " (got 1 " + (sum >= 1.0 ? "+ " : "- ") + num(std::fabs(sum - 1.0)) + ")");
}

struct PopulationIntegrator::Impl {
  Rates rates;
  PopulationOptions options;
  PopulationRhsData data;
  detail::CvodeHandle cvode;
  PopulationStats stats;
  Schedule step;  // advance(): one constant-shear segment, reused (no allocation per call)

  Impl(const Rates& r, const PopulationOptions& o)
      : rates(r), options(o), cvode(population_dim, population_rhs_cvode, population_jac_cvode, &data) {
    apply();
    step.segments.resize(1);
    step.segments.front().label = "advance";
  }

  void apply() {
    check_options(options);
    check_rates(rates);
    data.beta_per_s = rates.beta_per_s;
    data.aN_per_s = rates.aN_per_s;
    data.kappa_over_cos = rates.kappa_over_cos;
    data.reflocculate = options.reflocculate;
    data.proportional_draw = options.hydration_draw == HydrationDraw::proportional;
    cvode.configure(options.rtol, options.atol, options.max_steps, options.max_order);
  }

  // start: the given start state, or nullptr for the schedule's own (mixing / rest closed form).
  template <class Sink>
  void integrate(const Schedule& schedule, const PopulationState* start,
                 std::span<const double> outputs_sorted, Sink&& sink) {
    stats = PopulationStats{};
    data.rhs_evals = 0;
    data.jac_evals = 0;
    double* y = cvode.y();
    to_population_vector(start != nullptr ? *start
                                          : initial_population_state(rates, schedule.t_start_s),
                         y);
    bool started = false;      // CVODE has run since the last reset of its counters
    // How the current segment is solved: CVODE, or one of the closed forms.
    enum class Mode { integrated, rest_closed, shear_closed } mode = Mode::integrated;
    double y0[population_dim];  // a closed form's start state (y is overwritten by each output)
    detail::ShearSegmentSolution shear;
    double t_segment = 0.0;
    auto restart = [&](double t0, double t_stop) {
      mode = Mode::integrated;
      t_segment = t0;
      const double tau = t_stop - t0;
      if (options.closed_form_rests && data.segment->is_rest()) {
        if (detail::rest_segment_validity(data, y, tau).valid()) {
          mode = Mode::rest_closed;
          for (int k = 0; k < population_dim; ++k) y0[k] = y[k];
          ++stats.closed_form_segments;
          return;
        }
        ++stats.closed_form_fallbacks;
      } else if (options.closed_form_shear && data.shear_constant && data.c_constant_per_s > 0.0) {
        const ShearSegmentValidity v = detail::prepare_shear_segment(data, y, tau, shear);
        if (v.valid()) {
          mode = Mode::shear_closed;
          ++stats.closed_form_segments;
          return;
        }
        if (v.check != ShearSegmentCheck::not_applicable) ++stats.closed_form_fallbacks;
      }
      if (started) add(stats, cvode.counters());  // CVodeReInit resets CVODE's counters
      // CVODE runs on the segment's own clock τ = t − t0 (0 at every restart): near τ = 0 time
      // then resolves steps far below the spacing of doubles at t0 (1.1e-13 s at 600 s), which
      // the first steps of a stiff restart can need. The RHS sees τ, so the segment starts at 0.
      data.segment_start_s = 0.0;
      cvode.restart(0.0, t_stop - t0);
      started = true;
      ++stats.reinits;
    };
    auto advance = [&](double tout) {
      switch (mode) {
        case Mode::rest_closed: detail::rest_segment_advance(data, y0, tout - t_segment, y); break;
        case Mode::shear_closed: detail::shear_segment_advance(shear, tout - t_segment, y); break;
        case Mode::integrated: cvode.advance(tout - t_segment); break;
      }
    };
    try {
      detail::walk_schedule(schedule, outputs_sorted, y, stats, data, restart, advance, sink);
    } catch (const std::runtime_error& e) {
      set_segment(data, nullptr, 0.0);
      throw std::runtime_error(failure_context(schedule, t_segment, mode == Mode::integrated) +
                               e.what());
    }
    if (started) add(stats, cvode.counters());
    stats.rhs_evals = data.rhs_evals;
    stats.jac_evals = data.jac_evals;
    set_segment(data, nullptr, 0.0);
  }

  // Where a numerical failure happened and which inputs set the numerics there (built only
  // on failure). t_segment: the start of the segment being solved.
  std::string failure_context(const Schedule& schedule, double t_segment, bool by_cvode) const {
    std::size_t k = 0;
    double t = schedule.t_start_s;
    while (k + 1 < schedule.segments.size() && t + schedule.segments[k].duration_s <= t_segment) {
      t += schedule.segments[k].duration_s;
      ++k;
    }
    std::string where = "population ODE failed";
    if (!schedule.segments.empty()) {
      const Segment& g = schedule.segments[k];
      const double rate = std::max(g.shear_rate_at(0.0), g.shear_rate_at(g.duration_s));
      where += " in segment " + std::to_string(k + 1) + " of " +
               std::to_string(schedule.segments.size()) + " ('" + g.label + "', " + num(t, 6) +
               " s to " + num(t + g.duration_s, 6) + " s after mixing, shear rate " +
               num(rate, 6) + " 1/s, c = " + num(rates.c_per_s(rate), 6) + " 1/s)";
    }
    where += std::string(" solved by ") + (by_cvode ? "CVODE" : "a closed form") + " with aN = " +
             num(rates.aN_per_s, 6) + " 1/s, beta = " + num(rates.beta_per_s, 6) +
             " 1/s, rtol " + num(options.rtol, 3) + ", atol " + num(options.atol, 3) +
             ". The stiffness comes from aN (N, eta_Pa_s), c (the shear rate, kappa, "
             "cos_theta_cm0) and beta (t_i_min, T_C); the tolerances of a scenario are verified "
             "in rtol [" + num(domain::min_rtol, 3) + ", " + num(domain::max_rtol, 3) +
             "], atol [" + num(domain::min_atol, 3) + ", " + num(domain::max_atol, 3) +
             "] (docs/KINETICS.md, numerical domain): ";
    return where;
  }

  PopulationResult run(const Schedule& schedule, const PopulationState* start,
                       std::span<const double> output_times_s) {
    detail::validate_schedule(schedule, output_times_s, rates.kappa_over_cos);
    const std::vector<double> outputs = detail::sorted_outputs(output_times_s);
    PopulationResult result;
    result.samples.reserve(outputs.size() + schedule.segments.size() + 1);
    integrate(schedule, start, outputs,
              [&](const PopulationSample& s) { result.samples.push_back(s); });
    result.stats = stats;
    return result;
  }
};

PopulationIntegrator::PopulationIntegrator(const Rates& rates, const PopulationOptions& options)
    : impl_(std::make_unique<Impl>(rates, options)) {}
PopulationIntegrator::~PopulationIntegrator() = default;
PopulationIntegrator::PopulationIntegrator(PopulationIntegrator&&) noexcept = default;
PopulationIntegrator& PopulationIntegrator::operator=(PopulationIntegrator&&) noexcept = default;

void PopulationIntegrator::set_rates(const Rates& rates) {
  impl_->rates = rates;
  impl_->apply();
}
void PopulationIntegrator::set_options(const PopulationOptions& options) {
  impl_->options = options;
  impl_->apply();
}
const PopulationOptions& PopulationIntegrator::options() const { return impl_->options; }
const PopulationStats& PopulationIntegrator::last_stats() const { return impl_->stats; }

PopulationResult PopulationIntegrator::run(const Schedule& schedule,
                                           std::span<const double> output_times_s) {
  return impl_->run(schedule, nullptr, output_times_s);
}

PopulationResult PopulationIntegrator::run(const PopulationState& start, const Schedule& schedule,
                                           std::span<const double> output_times_s) {
  validate_population_state(start);
  if (!(schedule.t_start_s == start.t_s))
    throw std::invalid_argument("schedule t_start_s (" + num(schedule.t_start_s) +
                                " s): must equal the start state's t_s (" + num(start.t_s) +
                                " s)");
  return impl_->run(schedule, &start, output_times_s);
}

PopulationStep PopulationIntegrator::advance(const PopulationState& from, double dt_s,
                                             double shear_rate_per_s) {
  validate_population_state(from);
  if (!(std::isfinite(dt_s) && dt_s > 0.0))
    throw std::invalid_argument("advance dt_s: must be finite and > 0 s (got " + num(dt_s) + ")");
  if (!(from.t_s + dt_s > from.t_s && std::isfinite(from.t_s + dt_s)))
    throw std::invalid_argument("advance dt_s: " + num(dt_s) + " s does not advance t_s = " +
                                num(from.t_s) + " s in double precision");
  if (!(from.t_s + dt_s <= domain::max_time_after_mixing_s))
    throw std::invalid_argument("advance dt_s: t_s + dt_s = " + num(from.t_s + dt_s, 6) +
                                " s after mixing, beyond the verified " +
                                num(domain::max_time_after_mixing_s, 6) + " s");
  if (!(std::isfinite(shear_rate_per_s) && shear_rate_per_s >= 0.0))
    throw std::invalid_argument("advance shear_rate_per_s: must be finite and >= 0 1/s (got " +
                                num(shear_rate_per_s) + ")");
  if (!(impl_->rates.c_per_s(shear_rate_per_s) <= domain::max_shear_c_per_s))
    throw std::invalid_argument(
        "advance shear_rate_per_s: " + num(shear_rate_per_s, 6) +
        " 1/s gives c = kappa*shear/cos(theta_cm0) = " +
        num(impl_->rates.c_per_s(shear_rate_per_s), 6) + " 1/s, above the verified " +
        num(domain::max_shear_c_per_s, 6) + " 1/s (every floc is broken within " +
        num(1.0 / domain::max_shear_c_per_s, 6) + " s there)");
  Impl& m = *impl_;
  m.step.t_start_s = from.t_s;
  Segment& g = m.step.segments.front();
  g.duration_s = dt_s;
  g.shear_rate_start_per_s = shear_rate_per_s;
  g.shear_rate_end_per_s = shear_rate_per_s;
  PopulationStep out;
  m.integrate(m.step, &from, {}, [&](const PopulationSample& s) { out.state = s.state; });
  out.stats = m.stats;
  return out;
}

PopulationState PopulationIntegrator::final_state(const Schedule& schedule) {
  detail::validate_schedule(schedule, {}, impl_->rates.kappa_over_cos);
  PopulationState last;
  impl_->integrate(schedule, nullptr, {}, [&](const PopulationSample& s) { last = s.state; });
  return last;
}

PopulationResult integrate_population(const KineticParameters& p, const Schedule& schedule,
                                      const PopulationOptions& options,
                                      std::span<const double> output_times_s) {
  PopulationIntegrator integrator(derive_rates(p), options);
  return integrator.run(schedule, output_times_s);
}

}  // namespace thixodem::kinetics
