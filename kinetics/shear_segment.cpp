#include "kinetics/shear_segment.hpp"

#include <gsl/gsl_mode.h>
#include <gsl/gsl_sf_airy.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kinetics/rest_segment.hpp"

namespace thixodem::kinetics {

namespace {

enum : int { H_ = 0, D_ = 1, F_ = 2, I_ = 3 };  // state indices (population_rhs.hpp)
constexpr double K = rest_segment_switch_margin;  // thresholds K ε, as for rests

// The four scaled Airy values at ξ > 0 (GSL: Ai·e^ζ, Ai'·e^ζ, Bi·e^−ζ, Bi'·e^−ζ). For ξ > 0
// GSL's scaled Airy functions have no error branch (no under/overflow), so the plain calls are
// used: the default GSL error handler is never reached and no global handler is touched.
struct Airy {
  double a, ad, b, bd;
};
Airy airy_scaled(double xi) {
  return {gsl_sf_airy_Ai_scaled(xi, GSL_PREC_DOUBLE), gsl_sf_airy_Ai_deriv_scaled(xi, GSL_PREC_DOUBLE),
          gsl_sf_airy_Bi_scaled(xi, GSL_PREC_DOUBLE), gsl_sf_airy_Bi_deriv_scaled(xi, GSL_PREC_DOUBLE)};
}

double switch_weight(double x, double eps) {  // min(1, e^{−x/ε}/x), as rest_segment.cpp
  if (!(x > 0.0)) return 1.0;
  const double a = x / eps;
  return a > 745.0 ? 0.0 : std::min(1.0, std::exp(-a) / x);
}

double exp_neg(double a) { return a > 745.5 ? 0.0 : std::exp(-a); }

PopulationRhsData shear_data(const Rates& r, double shear_rate_per_s, bool reflocculate,
                             bool proportional) {
  PopulationRhsData d;
  d.beta_per_s = r.beta_per_s;
  d.aN_per_s = r.aN_per_s;
  d.kappa_over_cos = r.kappa_over_cos;
  d.reflocculate = reflocculate;
  d.proportional_draw = proportional;
  d.shear_constant = true;
  d.c_constant_per_s = r.c_per_s(shear_rate_per_s);
  return d;
}

// The solution's constants at the segment start: 4 Airy evaluations at ξ0.
void fill_solution(double aN, double b, double c, const double* y0,
                   detail::ShearSegmentSolution& sol) {
  sol.aN = aN;
  sol.beta = b;
  sol.c = c;
  sol.B13 = std::cbrt(aN * c * b);
  sol.S0 = y0[D_] + y0[F_];
  sol.x_h0 = y0[H_];
  sol.x_i0 = y0[I_];
  const double q0 = 0.25 * c * c + aN * c * sol.S0;
  const double p0 = aN * y0[D_] + 0.5 * c;
  sol.xi0 = q0 / (sol.B13 * sol.B13);
  const Airy A0 = airy_scaled(sol.xi0);
  sol.rho0 = -(p0 * A0.a + sol.B13 * A0.ad) / (p0 * A0.b + sol.B13 * A0.bd);
}

}  // namespace

const char* shear_segment_check_name(ShearSegmentCheck c) {
  switch (c) {
    case ShearSegmentCheck::valid: return "valid";
    case ShearSegmentCheck::not_applicable: return "not applicable";
    case ShearSegmentCheck::negative_state: return "negative state";
    case ShearSegmentCheck::hydration_saturates: return "hydration saturates";
    case ShearSegmentCheck::flocs_exhausted: return "flocs exhausted";
    case ShearSegmentCheck::ill_conditioned: return "ill conditioned";
  }
  return "?";
}

namespace detail {

ShearSegmentValidity prepare_shear_segment(const PopulationRhsData& d, const double* y0,
                                           double tau, ShearSegmentSolution& sol) {
  ShearSegmentValidity v;
  if (!(tau >= 0.0)) throw std::invalid_argument("shear segment: duration must be >= 0 s");
  const double c = d.c_constant_per_s, aN = d.aN_per_s, b = d.beta_per_s;
  if (!d.shear_constant || !d.reflocculate || d.proportional_draw || !(c > 0.0) || !(aN > 0.0) ||
      !(b > 0.0)) {
    v.check = ShearSegmentCheck::not_applicable;
    return v;
  }
  for (int k = 0; k < population_dim; ++k)
    if (!(y0[k] >= 0.0)) {
      v.check = ShearSegmentCheck::negative_state;
      return v;
    }
  if (c > shear_segment_max_c_over_aN * aN) {
    v.check = ShearSegmentCheck::ill_conditioned;
    return v;
  }
  const double S0 = y0[D_] + y0[F_];
  const double S_end = S0 - b * tau;
  const double F_end = S_end + y0[I_];
  if (F_end < K * d.saturation_scale) {
    v.check = ShearSegmentCheck::hydration_saturates;
    return v;
  }
  const double q0 = 0.25 * c * c + aN * c * S0;
  const double p0 = aN * y0[D_] + 0.5 * c;
  const double x_d_max = (std::max(p0, std::sqrt(q0)) - 0.5 * c) / aN;
  const double x_f_min = std::min(y0[F_], S_end - x_d_max);
  if (x_f_min < K * d.floc_switch_scale) {
    v.check = ShearSegmentCheck::flocs_exhausted;
    return v;
  }
  v.deviation_bound =
      b * tau * (switch_weight(x_f_min, d.floc_switch_scale) + exp_neg(F_end / d.saturation_scale));

  fill_solution(aN, b, c, y0, sol);
  if (!std::isfinite(sol.rho0)) v.check = ShearSegmentCheck::ill_conditioned;
  return v;
}

void shear_segment_advance(const ShearSegmentSolution& s, double tau, double* y) {
  // Δξ = −B^{1/3} τ is used as computed, never as ξ − ξ0: with ξ0 up to ~1e9 (β → 0) that
  // difference would keep only the digits of Δξ above the spacing of doubles at ξ0.
  const double dxi = -s.B13 * tau;
  const double xi = s.xi0 + dxi;  // > 0: q(τ) > 0 while S > 0 (validity)
  const double sq = std::sqrt(xi), sq0 = std::sqrt(s.xi0);
  const double dzeta =
      (2.0 / 3.0) * dxi * (xi * xi + xi * s.xi0 + s.xi0 * s.xi0) / (xi * sq + s.xi0 * sq0);
  const double rho = s.rho0 * std::exp(2.0 * dzeta);
  const Airy A = airy_scaled(xi);
  const double p = -s.B13 * (A.ad + rho * A.bd) / (A.a + rho * A.b);
  y[H_] = s.x_h0 + s.beta * tau;           // Eq 1
  y[D_] = (p - 0.5 * s.c) / s.aN;          // Riccati solution
  y[F_] = s.S0 - s.beta * tau - y[D_];     // S = x_d + x_f falls at the rate β
  y[I_] = s.x_i0;
}

}  // namespace detail

ShearSegmentValidity shear_segment_validity(const Rates& r, const PopulationOptions& options,
                                            const PopulationState& s0, double shear_rate_per_s,
                                            double tau_s) {
  double y0[population_dim];
  to_population_vector(s0, y0);
  detail::ShearSegmentSolution sol;
  return detail::prepare_shear_segment(
      shear_data(r, shear_rate_per_s, options.reflocculate,
                 options.hydration_draw == HydrationDraw::proportional),
      y0, tau_s, sol);
}

PopulationState shear_segment_state(const Rates& r, const PopulationState& s0,
                                    double shear_rate_per_s, double tau_s) {
  if (!(r.c_per_s(shear_rate_per_s) > 0.0 && r.aN_per_s > 0.0 && r.beta_per_s > 0.0))
    throw std::invalid_argument("shear segment: c, aN and beta must be > 0");
  if (!(tau_s >= 0.0)) throw std::invalid_argument("shear segment: time must be >= 0 s");
  double y0[population_dim], y[population_dim];
  to_population_vector(s0, y0);
  // The solution's constants, without the validity verdict (the caller's responsibility).
  detail::ShearSegmentSolution sol;
  fill_solution(r.aN_per_s, r.beta_per_s, r.c_per_s(shear_rate_per_s), y0, sol);
  detail::shear_segment_advance(sol, tau_s, y);
  return from_population_vector(y, s0.t_s + tau_s);
}

}  // namespace thixodem::kinetics
