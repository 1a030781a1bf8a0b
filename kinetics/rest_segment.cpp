#include "kinetics/rest_segment.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace thixodem::kinetics {

namespace {

enum : int { H_ = 0, D_ = 1, F_ = 2, I_ = 3 };  // state indices (population_rhs.hpp)

// x_f(τ) of the flocculated-draw closed form (Eq 4's cancellation-free arrangement).
double x_f_flocculated(const PopulationRhsData& d, const double* y0, double tau) {
  const double z = d.aN_per_s * y0[D_] * tau;
  return y0[F_] + y0[D_] * (z / (1.0 + z)) - d.beta_per_s * tau;
}

// min(1, exp(−x/ε)/x) for x > 0: the largest share of the hydration that the ODE's smoothed
// draw gives to the dispersed pools when the flocs are x (see the header).
double switch_weight(double x, double eps) {
  if (!(x > 0.0)) return 1.0;
  const double a = x / eps;
  return a > 745.0 ? 0.0 : std::min(1.0, std::exp(-a) / x);
}

// An upper bound of x* = exp(−x*/ε): below x* the weight above is 1, and ∫_{x*}^∞ exp(−x/ε)/x dx
// = E1(x*/ε) ≤ exp(−x*/ε)·ε/x* = ε, so ∫_{x0}^∞ weight dx ≤ max(0, x* − x0) + ε.
// a = x*/ε solves a = −ln(a ε): the iteration contracts with factor −1/a ≈ −0.09 (ε = 1e-6),
// alternating around a*; it starts above a* (a0 = −ln ε), so every even iterate is above it
// too: after 6 iterations a ≥ a* = 11.39 to ~1e-6 — an upper bound, as the check needs.
double switch_point_bound(double eps) {
  double a = -std::log(eps);
  if (!(a > 2.0)) return rest_segment_switch_margin * eps;  // ε not small: the plain threshold
  for (int i = 0; i < 6; ++i) a = -std::log(a * eps);
  return a * eps;
}

double saturation_weight(double F, double eps) {
  const double a = F / eps;
  return a > 745.0 ? 0.0 : std::exp(-a);
}

PopulationRhsData rhs_data(const Rates& r, HydrationDraw draw) {
  PopulationRhsData d;
  d.beta_per_s = r.beta_per_s;
  d.aN_per_s = r.aN_per_s;
  d.kappa_over_cos = r.kappa_over_cos;
  d.proportional_draw = draw == HydrationDraw::proportional;
  return d;
}

}  // namespace

const char* rest_segment_check_name(RestSegmentCheck c) {
  switch (c) {
    case RestSegmentCheck::valid: return "valid";
    case RestSegmentCheck::hydration_saturates: return "hydration saturates";
    case RestSegmentCheck::flocs_exhausted: return "flocs exhausted";
    case RestSegmentCheck::negative_state: return "negative state";
  }
  return "?";
}

namespace detail {

RestSegmentValidity rest_segment_validity(const PopulationRhsData& d, const double* y0, double tau) {
  RestSegmentValidity v;
  if (!(tau >= 0.0)) throw std::invalid_argument("rest segment: duration must be >= 0 s");
  for (int k = 0; k < population_dim; ++k)
    if (!(y0[k] >= 0.0)) {
      v.check = RestSegmentCheck::negative_state;
      return v;
    }
  constexpr double K = rest_segment_switch_margin;
  const double b = d.beta_per_s;
  const double F0 = y0[D_] + y0[F_] + y0[I_];
  const double F_end = F0 - b * tau;  // free material falls at exactly β (no saturation)
  if (F_end < K * d.saturation_scale) {
    v.check = RestSegmentCheck::hydration_saturates;
    return v;
  }
  double omitted_time = tau * saturation_weight(F_end, d.saturation_scale);  // ∫ exp(−F/ε_s) dt
  if (!d.proportional_draw) {
    const double eps = d.floc_switch_scale;
    const double x0 = y0[F_];
    const double x_end = x_f_flocculated(d, y0, tau);
    if (x_end < K * eps) {
      v.check = RestSegmentCheck::flocs_exhausted;
      return v;
    }
    if (x0 >= K * eps) {
      // Concave x_f: its minimum over the segment is at an end.
      omitted_time += tau * switch_weight(std::min(x0, x_end), eps);
    } else {
      // Start inside the switch region (e.g. the mixing state, x_f0 = 0): valid only if the flocs
      // grow there; x_f ≥ the chord of the concave x_f on [0, t1], x_f ≥ min(x1, x_end) after t1.
      const double slope = d.aN_per_s * y0[D_] * y0[D_] - b;
      if (!(slope > 0.0)) {
        v.check = RestSegmentCheck::flocs_exhausted;
        return v;
      }
      const double t1 = std::min(tau, 2.0 * K * eps / slope);
      const double x1 = x_f_flocculated(d, y0, t1);
      if (!(x1 >= K * eps)) {  // only when t1 = τ, and then x_end ≥ K ε was checked: rounding
        v.check = RestSegmentCheck::flocs_exhausted;
        return v;
      }
      // Weight decreasing in x_f and x_f ≥ chord: ∫_0^t1 weight dt ≤ t1/(x1 − x0) ∫_x0^x1 weight dx.
      const double below = t1 / (x1 - x0) * (std::max(0.0, switch_point_bound(eps) - x0) + eps);
      omitted_time += below + tau * switch_weight(std::min(x1, x_end), eps);
    }
  }
  v.deviation_bound = b * omitted_time;
  if (v.deviation_bound > rest_segment_max_deviation) v.check = RestSegmentCheck::flocs_exhausted;
  return v;
}

void rest_segment_advance(const PopulationRhsData& d, const double* y0, double tau, double* y) {
  const double b = d.beta_per_s;
  const double x_d0 = y0[D_];
  if (!d.proportional_draw) {
    const double z = d.aN_per_s * x_d0 * tau;
    y[H_] = y0[H_] + b * tau;                          // Eq 1
    y[D_] = x_d0 / (1.0 + z);                          // Eq 3 from x_d0
    y[F_] = y0[F_] + x_d0 * (z / (1.0 + z)) - b * tau; // conservation (Eq 4's arrangement)
    y[I_] = y0[I_];
    return;
  }
  // Proportional draw: Bernoulli equation for x_d with F = F0 − βτ (header).
  const double F0 = x_d0 + y0[F_] + y0[I_];
  const double ratio = F0 > 0.0 ? 1.0 - b * tau / F0 : 0.0;  // F/F0
  const double w = F0 > 0.0 ? d.aN_per_s * x_d0 * tau * (1.0 - b * tau / (2.0 * F0)) : 0.0;
  y[H_] = y0[H_] + b * tau;
  y[D_] = ratio * x_d0 / (1.0 + w);
  y[F_] = ratio * (y0[F_] + x_d0 * (w / (1.0 + w)));
  y[I_] = ratio * y0[I_];
}

}  // namespace detail

RestSegmentValidity rest_segment_validity(const Rates& r, HydrationDraw draw,
                                          const PopulationState& s0, double tau_s) {
  double y0[population_dim];
  to_population_vector(s0, y0);
  return detail::rest_segment_validity(rhs_data(r, draw), y0, tau_s);
}

PopulationState rest_segment_state(const Rates& r, HydrationDraw draw, const PopulationState& s0,
                                   double tau_s) {
  if (!(tau_s >= 0.0)) throw std::invalid_argument("rest segment: time must be >= 0 s");
  double y0[population_dim], y[population_dim];
  to_population_vector(s0, y0);
  detail::rest_segment_advance(rhs_data(r, draw), y0, tau_s, y);
  return from_population_vector(y, s0.t_s + tau_s);
}

}  // namespace thixodem::kinetics
