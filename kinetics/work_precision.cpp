#include "kinetics/work_precision.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <numbers>
#include <string>

#include "kinetics/gsl_crosscheck.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rest_segment.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"
#include "kinetics/shear_segment.hpp"

namespace thixodem::kinetics {

Schedule default_work_precision_schedule() {
  Schedule s;
  s.t_start_s = 0.0;
  Segment rest;
  rest.label = "rest";
  rest.duration_s = 300.0;
  s.segments.push_back(rest);
  for (const double rpm : {0.5, 1.0, 2.5, 5.0, 10.0, 5.0, 2.5, 1.0, 0.5}) {
    Segment g;
    char label[32];
    std::snprintf(label, sizeof label, "%g rpm", rpm);
    g.label = label;
    g.duration_s = 30.0;
    // γ̇ = 2ω for a rotor in a wide beaker (audit B4 assumption).
    g.shear_rate_start_per_s = g.shear_rate_end_per_s = 2.0 * 2.0 * std::numbers::pi * rpm / 60.0;
    s.segments.push_back(g);
  }
  return s;
}

namespace {

using Clock = std::chrono::steady_clock;

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Timing {
  double wall_us = 0.0, cpu_us = 0.0;
  long repeats = 0;
};

// µs per call of `f`: 5 batches, each running for at least min_seconds/5 (and min_repeats calls
// in total); the fastest batch's mean is reported (wall clock and thread CPU time separately),
// which is robust against other processes sharing the machine.
template <class F>
Timing time_per_call(F&& f, double min_seconds, int min_repeats) {
  constexpr int batches = 5;
  Timing t;
  double best_wall = std::numeric_limits<double>::infinity();
  double best_cpu = std::numeric_limits<double>::infinity();
  for (int b = 0; b < batches; ++b) {
    long n = 0;
    const auto start = Clock::now();
    const double cpu_start = thread_cpu_s();
    double elapsed = 0.0;
    do {
      f();
      ++n;
      elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    } while (elapsed < min_seconds / batches || n * batches < min_repeats);
    const double cpu = thread_cpu_s() - cpu_start;
    t.repeats += n;
    best_wall = std::min(best_wall, elapsed / static_cast<double>(n));
    best_cpu = std::min(best_cpu, cpu / static_cast<double>(n));
  }
  t.wall_us = best_wall * 1e6;
  t.cpu_us = best_cpu * 1e6;
  return t;
}

void set_timing(WorkPrecisionRow& row, const Timing& t) {
  row.us_per_prediction = t.wall_us;
  row.cpu_us_per_prediction = t.cpu_us;
  row.repeats = t.repeats;
}

std::string fmt_g(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

double max_state_diff(const PopulationState& a, const PopulationState& b) {
  return std::max({std::fabs(a.x_h - b.x_h), std::fabs(a.x_d - b.x_d), std::fabs(a.x_f - b.x_f)});
}

double max_error(const PopulationResult& r, const PopulationResult& ref) {
  double e = 0.0;
  const std::size_t n = std::min(r.samples.size(), ref.samples.size());
  for (std::size_t i = 0; i < n; ++i) e = std::max(e, max_state_diff(r.samples[i].state, ref.samples[i].state));
  return e;
}

// Error at the end of the first segment against Eqs 1/3/4 when that segment is a rest from
// mixing (the only piece of the schedule with an exact solution); NaN otherwise.
double error_vs_exact_rest(const Rates& rates, const Schedule& s, const PopulationResult& r) {
  if (s.t_start_s != 0.0 || s.segments.empty() || !s.segments.front().is_rest() || r.samples.size() < 2)
    return std::numeric_limits<double>::quiet_NaN();
  const RestState ex = rest_state(rates, s.segments.front().duration_s);
  const PopulationState& st = r.samples[1].state;
  return std::max({std::fabs(st.x_h - ex.x_h), std::fabs(st.x_d - ex.x_d), std::fabs(st.x_f - ex.x_f)});
}

void fill_stats(WorkPrecisionRow& row, const PopulationStats& s) {
  row.steps = s.steps;
  row.rhs_evals = s.rhs_evals;
  row.jac_evals = s.jac_evals;
  row.err_test_fails = s.err_test_fails;
  row.closed_form_segments = s.closed_form_segments;
}

}  // namespace

WorkPrecisionReport measure_work_precision(const KineticParameters& p, const Schedule& schedule,
                                           const WorkPrecisionOptions& o) {
  const Rates rates = derive_rates(p);
  WorkPrecisionReport rep;
  rep.schedule_description = std::to_string(schedule.segments.size()) + " segments from t = " +
                             fmt_g(schedule.t_start_s) + " s to " + fmt_g(schedule.t_end_s()) +
                             " s (" + p.name + ")";

  PopulationOptions ref_opt;
  ref_opt.rtol = o.reference_rtol;
  ref_opt.atol = 1e-18;
  ref_opt.closed_form_rests = false;  // a pure integration, like its rk8pd cross-check
  PopulationIntegrator ref_integrator(rates, ref_opt);
  const PopulationResult ref = ref_integrator.run(schedule);
  const PopulationResult ref_rk = integrate_population_gsl(rates, schedule, ref_opt, GslMethod::rk8pd);
  rep.reference_spread = max_error(ref_rk, ref);
  rep.reference_error_vs_exact_rest = error_vs_exact_rest(rates, schedule, ref);
  rep.reference_description = "CVODE BDF at rtol " + fmt_g(o.reference_rtol) +
                              ", atol 1e-18, cross-checked against GSL rk8pd at the same tolerances";

  auto make_row = [&](const std::string& method, double rtol, double atol) {
    WorkPrecisionRow row;
    row.method = method;
    row.rtol = rtol;
    row.atol = atol;
    return row;
  };

  PopulationIntegrator cvode(rates, PopulationOptions{});
  for (const double rtol : o.rtols) {
    PopulationOptions opt;
    opt.rtol = rtol;
    opt.atol = std::max(rtol * o.atol_factor, 1e-16);
    struct Variant { const char* name; bool rests, shear; };
    for (const Variant& variant : {Variant{"cvode-bdf", true, false}, Variant{"cvode-bdf-ode-rests", false, false},
                                   Variant{"cvode-bdf+closed-form-shear", true, true}}) {
      PopulationOptions copt = opt;
      copt.closed_form_rests = variant.rests;
      copt.closed_form_shear = variant.shear;
      cvode.set_options(copt);
      WorkPrecisionRow row = make_row(variant.name, opt.rtol, opt.atol);
      PopulationResult r = cvode.run(schedule);
      row.max_error = max_error(r, ref);
      row.error_vs_exact_rest = error_vs_exact_rest(rates, schedule, r);
      fill_stats(row, r.stats);
      set_timing(row, time_per_call([&] { r = cvode.run(schedule); }, o.min_seconds_per_point,
                                    o.min_repeats));
      rep.rows.push_back(row);
    }
    if (!o.include_gsl) continue;
    for (const GslMethod m : {GslMethod::msbdf, GslMethod::rk8pd, GslMethod::rkf45}) {
      WorkPrecisionRow row = make_row(gsl_method_name(m), opt.rtol, opt.atol);
      PopulationResult r = integrate_population_gsl(rates, schedule, opt, m);
      row.max_error = max_error(r, ref);
      row.error_vs_exact_rest = error_vs_exact_rest(rates, schedule, r);
      fill_stats(row, r.stats);
      set_timing(row, time_per_call([&] { r = integrate_population_gsl(rates, schedule, opt, m); },
                                    o.min_seconds_per_point, o.min_repeats));
      rep.rows.push_back(row);
    }
  }

  // Closed forms: cost of one evaluation (they cannot follow a multi-segment schedule; error
  // fields are NaN = not applicable, except the rest form, compared with the reference ODE).
  volatile double sink = 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    WorkPrecisionRow row = make_row("closed-form rest (Eqs 1/3/4)", 0.0, 0.0);
    const double t_rest = schedule.segments.empty() ? schedule.t_start_s : schedule.t_start_s + schedule.segments.front().duration_s;
    const RestState ex = rest_state(rates, t_rest);
    row.max_error = ref.samples.size() > 1 ? std::max({std::fabs(ex.x_h - ref.samples[1].state.x_h),
                                                       std::fabs(ex.x_d - ref.samples[1].state.x_d),
                                                       std::fabs(ex.x_f - ref.samples[1].state.x_f)})
                                           : nan;
    row.error_vs_exact_rest = 0.0;
    double t = t_rest;
    set_timing(row, time_per_call([&] { sink = sink + rest_state(rates, t).x_f; t += 1e-9; },
                                  o.min_seconds_per_point, o.min_repeats));
    rep.rows.push_back(row);
  }
  {
    // The rest segment from ANY state (rest_segment.hpp): validity check + state, as the
    // integrator does it per rest segment. Error: from the schedule's start state over its first
    // segment (when that is a rest) against the reference.
    WorkPrecisionRow row = make_row("closed-form rest segment", 0.0, 0.0);
    const PopulationState s0 = initial_population_state(rates, schedule.t_start_s);
    const double tau = schedule.segments.empty() ? 0.0 : schedule.segments.front().duration_s;
    const bool first_is_rest = !schedule.segments.empty() && schedule.segments.front().is_rest();
    const PopulationState e = rest_segment_state(rates, HydrationDraw::flocculated, s0, tau);
    row.max_error = first_is_rest && ref.samples.size() > 1 ? max_state_diff(e, ref.samples[1].state) : nan;
    row.error_vs_exact_rest = first_is_rest && schedule.t_start_s == 0.0
                                  ? max_state_diff(e, initial_population_state(rates, tau))
                                  : nan;
    double t = tau;
    set_timing(row, time_per_call(
                        [&] {
                          const RestSegmentValidity v = rest_segment_validity(rates, HydrationDraw::flocculated, s0, t);
                          sink = sink + rest_segment_state(rates, HydrationDraw::flocculated, s0, t).x_f +
                                 v.deviation_bound;
                          t += 1e-9;
                        },
                        o.min_seconds_per_point, o.min_repeats));
    rep.rows.push_back(row);
  }
  {
    // A constant-shear segment from any state (shear_segment.hpp): validity + state, as the
    // integrator does per segment. Error: the first shear segment of the schedule from the
    // reference's state at its start, against the reference at its end.
    WorkPrecisionRow row = make_row("closed-form shear segment", 0.0, 0.0);
    row.max_error = nan;
    row.error_vs_exact_rest = nan;
    std::size_t k = 0;
    while (k < schedule.segments.size() && schedule.segments[k].is_rest()) ++k;
    PopulationOptions so;
    if (k < schedule.segments.size() && k + 1 < ref.samples.size()) {
      const Segment& g = schedule.segments[k];
      const PopulationState& s0 = ref.samples[k].state;
      const double rate = g.shear_rate_at(0.0);
      if (!g.shear_rate_of_time && g.shear_rate_start_per_s == g.shear_rate_end_per_s &&
          shear_segment_validity(rates, so, s0, rate, g.duration_s).valid()) {
        row.max_error = max_state_diff(shear_segment_state(rates, s0, rate, g.duration_s), ref.samples[k + 1].state);
        double t = g.duration_s;
        set_timing(row, time_per_call(
                            [&] {
                              const ShearSegmentValidity v = shear_segment_validity(rates, so, s0, rate, t);
                              sink = sink + shear_segment_state(rates, s0, rate, t).x_f + v.deviation_bound;
                              t += 1e-9;
                            },
                            o.min_seconds_per_point, o.min_repeats));
      }
    }
    rep.rows.push_back(row);
  }
  struct Form { const char* name; ShearClosedForm (*f)(const Rates&, double, double, double); };
  for (const Form& form : {Form{"closed-form eq12-exact", &eq12_exact}, Form{"closed-form eq12-printed", &eq12_printed},
                           Form{"closed-form eq10", &eq10_exponential}}) {
    WorkPrecisionRow row = make_row(form.name, 0.0, 0.0);
    row.max_error = nan;
    row.error_vs_exact_rest = nan;
    double ts = 30.0;
    set_timing(row, time_per_call([&] { sink = sink + form.f(rates, 300.0, ts, 2.094).x_fa; ts += 1e-9; },
                                  o.min_seconds_per_point, o.min_repeats));
    rep.rows.push_back(row);
  }
  return rep;
}

}  // namespace thixodem::kinetics
