#pragma once
// Internal: the schedule semantics shared by the CVODE and the GSL population integrators —
// validation, initial state, output times, the clamp of tiny negatives and the walk over
// segments (restart at each boundary, advance to each output and each segment end).
#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "kinetics/population_ode.hpp"
#include "kinetics/population_rhs.hpp"

namespace thixodem::kinetics::detail {

inline void validate_schedule(const Schedule& s, std::span<const double> outputs) {
  if (!(std::isfinite(s.t_start_s) && s.t_start_s >= 0.0))
    throw std::invalid_argument("schedule t_start_s: must be finite and >= 0 s");
  // The message is built only on failure: no allocation per prediction.
  auto where = [&](std::size_t k) {
    return "segment " + std::to_string(k) + " ('" + s.segments[k].label + "')";
  };
  for (std::size_t k = 0; k < s.segments.size(); ++k) {
    const Segment& g = s.segments[k];
    if (!(std::isfinite(g.duration_s) && g.duration_s > 0.0))
      throw std::invalid_argument(where(k) + " duration_s: must be finite and > 0 s");
    for (const double rate : {g.shear_rate_at(0.0), g.shear_rate_at(g.duration_s)})
      if (!(std::isfinite(rate) && rate >= 0.0))
        throw std::invalid_argument(where(k) + " shear rate: must be finite and >= 0 1/s");
  }
  const double t0 = s.t_start_s, t1 = s.t_end_s();
  const double slack = 1e-12 * std::max(1.0, t1);
  for (const double t : outputs)
    if (!(std::isfinite(t) && t >= t0 - slack && t <= t1 + slack))
      throw std::invalid_argument("output time " + std::to_string(t) +
                                  " s: outside the schedule [" + std::to_string(t0) + ", " +
                                  std::to_string(t1) + "] s");
}

// Projects the integrator's state in place onto the physical simplex — negatives (rounding or
// an overshoot of the integrator at a corner such as hydration saturation) clamped to 0 and
// counted, then the sum renormalised to 1 (the RHS conserves it, so the correction is at
// rounding level; the largest one is kept in stats) — and returns it as a PopulationState.
inline PopulationState clamp_state(double t, double* y, PopulationStats& stats) {
  double sum = 0.0;
  for (int k = 0; k < population_dim; ++k) {
    if (y[k] < 0.0 || std::isnan(y[k])) {
      ++stats.negative_clamps;
      stats.max_negative_clamped = std::max(stats.max_negative_clamped, std::fabs(y[k]));
      y[k] = 0.0;
    }
    sum += y[k];
  }
  stats.max_sum_correction = std::max(stats.max_sum_correction, std::fabs(sum - 1.0));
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
