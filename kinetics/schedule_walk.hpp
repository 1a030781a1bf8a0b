#pragma once
// Internal: the schedule semantics shared by the CVODE and the GSL population integrators —
// validation, initial state, output times, the clamp of tiny negatives and the walk over
// segments (restart at each boundary, advance to each output and each segment end).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "kinetics/numerical_domain.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/population_rhs.hpp"

namespace thixodem::kinetics::detail {

// The schedule inside the numerical domain (numerical_domain.hpp): times after mixing finite,
// ≥ 0 and ≤ max_time_after_mixing_s, every segment advancing t in double precision, shear rates
// finite, ≥ 0 and with c = kappa_over_cos · γ̇ ≤ max_shear_c_per_s at both ends of a segment (a
// ramp is linear between them; a function of time is checked at its ends only).
inline void validate_schedule(const Schedule& s, std::span<const double> outputs,
                              double kappa_over_cos) {
  namespace dom = domain;
  auto g = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return std::string(buf);
  };
  if (!(std::isfinite(s.t_start_s) && s.t_start_s >= 0.0 && s.t_start_s <= dom::max_time_after_mixing_s))
    throw std::invalid_argument("schedule t_start_s: must be a time in [0, " +
                                g(dom::max_time_after_mixing_s) + "] s after mixing (got " +
                                g(s.t_start_s) + ")");
  // The message is built only on failure: no allocation per prediction.
  auto where = [&](std::size_t k) {
    return "segment " + std::to_string(k) + " ('" + s.segments[k].label + "')";
  };
  double t = s.t_start_s;
  for (std::size_t k = 0; k < s.segments.size(); ++k) {
    const Segment& seg = s.segments[k];
    if (!(std::isfinite(seg.duration_s) && seg.duration_s > 0.0))
      throw std::invalid_argument(where(k) + " duration_s: must be finite and > 0 s");
    const double t_end = t + seg.duration_s;  // the walk's accumulation
    if (!(t_end > t))
      throw std::invalid_argument(where(k) + " duration_s: " + g(seg.duration_s) +
                                  " s does not advance t = " + g(t) + " s in double precision");
    if (!(t_end <= dom::max_time_after_mixing_s))
      throw std::invalid_argument(where(k) + " duration_s: the schedule would reach " + g(t_end) +
                                  " s after mixing, beyond the verified " +
                                  g(dom::max_time_after_mixing_s) + " s");
    for (const double rate : {seg.shear_rate_at(0.0), seg.shear_rate_at(seg.duration_s)}) {
      if (!(std::isfinite(rate) && rate >= 0.0))
        throw std::invalid_argument(where(k) + " shear rate: must be finite and >= 0 1/s");
      if (!(kappa_over_cos * rate <= dom::max_shear_c_per_s))
        throw std::invalid_argument(
            where(k) + " shear rate: " + g(rate) + " 1/s gives c = kappa*shear/cos(theta_cm0) = " +
            g(kappa_over_cos * rate) + " 1/s, above the verified " + g(dom::max_shear_c_per_s) +
            " 1/s (shear breaks every floc within " + g(1.0 / dom::max_shear_c_per_s) +
            " s there; lower the shear rate or kappa)");
    }
    t = t_end;
  }
  const double t0 = s.t_start_s, t1 = s.t_end_s();
  const double slack = 1e-12 * std::max(1.0, t1);
  for (const double out : outputs)
    if (!(std::isfinite(out) && out >= t0 - slack && out <= t1 + slack))
      throw std::invalid_argument("output time " + std::to_string(out) +
                                  " s: outside the schedule [" + std::to_string(t0) + ", " +
                                  std::to_string(t1) + "] s");
}

// Projects the integrator's state in place onto the physical simplex — negatives (rounding or
// an overshoot of the integrator at a corner such as hydration saturation) clamped to 0 and
// counted, then the sum renormalised to 1 (the RHS conserves it, so the correction is at
// rounding level; the largest one is kept in stats) — and returns it as a PopulationState.
inline PopulationState clamp_state(double t, double* y, PopulationStats& stats) {
  // Beyond rounding, the integration went wrong (numerical_domain.hpp): clamping and
  // renormalising would hide it (a lost mass of flocs once came out as x_h = 1 with no clamp
  // reported). Built only on failure.
  auto fail = [&](const char* what, double sum) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "the fractions at t = %.9g s %s (x_h %.3g, x_d %.3g, x_f %.3g, x_i %.3g, sum "
                  "%.6g): more than %g from the simplex is an integration failure, not rounding",
                  t, what, y[0], y[1], y[2], y[3], sum, domain::max_sum_defect);
    throw std::runtime_error(buf);
  };
  double raw_sum = 0.0;
  for (int k = 0; k < population_dim; ++k) raw_sum += y[k];
  if (!std::isfinite(raw_sum)) fail("are not finite", raw_sum);
  if (!(std::fabs(raw_sum - 1.0) <= domain::max_sum_defect)) fail("do not sum to 1", raw_sum);
  double sum = 0.0;
  for (int k = 0; k < population_dim; ++k) {
    if (y[k] < 0.0) {
      ++stats.negative_clamps;
      stats.max_negative_clamped = std::max(stats.max_negative_clamped, -y[k]);
      y[k] = 0.0;
    }
    sum += y[k];
  }
  stats.max_sum_correction = std::max(stats.max_sum_correction, std::fabs(sum - 1.0));
  if (!(std::fabs(sum - 1.0) <= domain::max_sum_defect)) fail("had negatives clamped", sum);
  if (sum > 0.0 && sum != 1.0)
    for (int k = 0; k < population_dim; ++k) y[k] /= sum;
  return from_population_vector(y, t);
}

// Integrator concept: y holds the start state (to_population_vector; the walk projects it);
// restart(t0, t_stop) from y at the start of every segment (data.segment
// already points at it; the integrator counts its own re-initialisations and may solve a rest
// segment in closed form instead); advance(tout) → y at tout.
// sink(sample) receives the start, every output inside a segment and every segment end.
template <class Restart, class Advance, class Sink>
void walk_schedule(const Schedule& schedule, std::span<const double> outputs_sorted, double* y,
                   PopulationStats& stats, PopulationRhsData& data, Restart&& restart,
                   Advance&& advance, Sink&& sink) {
  double t = schedule.t_start_s;
  const double slack = 1e-12 * std::max(1.0, schedule.t_end_s());
  PopulationSample start;
  start.state = clamp_state(t, y, stats);
  start.segment = -1;
  start.shear_rate_per_s = schedule.segments.empty() ? 0.0 : schedule.segments.front().shear_rate_at(0.0);
  sink(start);
  std::size_t next = 0;
  while (next < outputs_sorted.size() && outputs_sorted[next] <= t + slack) ++next;
  for (std::size_t k = 0; k < schedule.segments.size(); ++k) {
    const Segment& g = schedule.segments[k];
    const double t_end = t + g.duration_s;  // same accumulation as Schedule::t_end_s()
    set_segment(data, &g, t);
    restart(t, t_end);
    for (; next < outputs_sorted.size() && outputs_sorted[next] < t_end - slack; ++next) {
      const double tout = outputs_sorted[next];
      advance(tout);
      PopulationSample s;
      s.state = clamp_state(tout, y, stats);
      s.segment = static_cast<int>(k);
      s.shear_rate_per_s = g.shear_rate_at(tout - t);
      sink(s);
    }
    while (next < outputs_sorted.size() && outputs_sorted[next] <= t_end + slack) ++next;
    advance(t_end);
    PopulationSample s;
    s.state = clamp_state(t_end, y, stats);
    s.segment = static_cast<int>(k);
    s.shear_rate_per_s = g.shear_rate_at(g.duration_s);
    sink(s);
    t = t_end;
    // The next segment starts from the PopulationState just reported, loaded and projected
    // exactly as a run that starts from that state would load it (the walk's start above): a
    // segment boundary is a restart from the stored state. Reloading matters where
    // x_d_inert > 0 (y_d = (y_d + y_i) − y_i is not exact in rounding); projecting again
    // matters at rounding level (the renormalised sum need not be exactly 1). This is what
    // makes a chain of PopulationIntegrator::advance calls bit-identical to one run over the
    // same segments.
    if (k + 1 < schedule.segments.size()) {
      to_population_vector(s.state, y);
      clamp_state(t, y, stats);
    }
  }
}

inline std::vector<double> sorted_outputs(std::span<const double> outputs) {
  std::vector<double> v(outputs.begin(), outputs.end());
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace thixodem::kinetics::detail
