#pragma once
// Exact solution of the population ODE (population_rhs.hpp, audit A4) over a REST segment
// (γ̇ ≡ 0, so c = 0 and the reflocculation switch plays no part) from ANY state — not only from
// the rest manifold of Eqs 1/3/4, e.g. right after a shear segment. PopulationIntegrator uses it
// for rest segments and for output times inside them (PopulationOptions::closed_form_rests).
//
// State at the segment start (time t0): x_h0, x_d0 (Brownian-mobile), x_f0, x_i0 (inert);
// τ = t − t0 ≥ 0. While the free material F = x_f + x_d + x_i stays ≫ ε_s (no saturation) the
// total hydration rate is exactly β (Eq 1), and:
//
//  * flocculated draw (default), while the flocs stay ≫ ε_f (δ = exp(−x_f/ε_f) = 0 to rounding,
//    so hydration takes flocs only):
//        x_d = x_d0 / (1 + z),   z = aN x_d0 τ                     (Eq 3 from x_d0, any x_d0)
//        x_f = x_f0 + x_d0 · z/(1 + z) − β τ                        (conservation, no cancellation)
//        x_h = x_h0 + β τ,   x_i = x_i0                             (Eq 1; the inert pool rests)
//    From the mixing state (x_h0 = x_i0 = 0, x_f0 = 1 − x_d0) this is Eqs 1/3/4 exactly.
//  * proportional draw (h_• = β x_•/F): F = F0 − β τ, and dx_d/dt = −aN x_d² − β x_d/F is a
//    Bernoulli equation: u = 1/x_d obeys (u F)' = aN F, so
//        x_d = (F/F0) · x_d0 / (1 + w),   w = aN x_d0 τ (1 − β τ/(2 F0))
//        x_i = (F/F0) · x_i0,   x_f = (F/F0) · (x_f0 + x_d0 · w/(1 + w)),   x_h = x_h0 + β τ
//    (x_f + x_d + x_i = F exactly; no subtraction of close numbers).
//
// Validity (rest_segment_validity). The ODE is this model with its two switches smoothed over
// ε_s = ε_f = 1e-6 (population_rhs.hpp); the closed form is their sharp limit. Thresholds K ε
// with K = 50 (exp(−50) = 2e-22):
//  * hydration_saturates: F at the segment end < K ε_s (F falls at the rate β, so the end is its
//    minimum): the ODE's hydration stops there, the closed form's would not.
//  * flocs_exhausted (flocculated draw only): x_f < K ε_f at the segment end; or x_f < K ε_f at
//    the start while the flocs are not growing there (aN x_d0² ≤ β). x_f is concave at rest
//    (x_f'' = −2 aN² x_d³ ≤ 0), so its minimum over the segment is at one of its two ends:
//    checking both ends covers every time inside.
//  * deviation_bound: a rigorous upper bound of the hydration the closed form moves differently
//    from the ODE with its smoothed switches, β ∫ (min(1, δ/x_f) + exp(−F/ε_s)) dt; the state
//    difference stays below it (at rest a perturbation of x_d decays, conservation fixes x_f).
//    Above K ε_f the weight is < exp(−50)/(50 ε_f) = 4e-18, so the bound is ≤ 4e-18 β τ — a
//    rounding-level difference. A start inside the switch region (the mixing state has x_f0 = 0)
//    adds the hydration the ODE draws from x_d while x_f passes x* = exp(−x*/ε_f) = 11.4 ε_f;
//    with the chord of the concave x_f as its lower bound this is ≤ β (x* + ε_f)/(aN x_d0² − β)
//    = 1.1e-10 from mixing (S1, 20 °C; 2.5e-10 at 35 °C). That difference lives ≈ 2 µs in the
//    ODE and then decays like 1/(1 + aN t)² (test "closed-form rest from mixing").
//    Accepted when ≤ rest_segment_max_deviation (1e-9).
//  * negative_state: a negative fraction at the start (the integrators project their states,
//    so only a caller's bad input).
// When it is not valid, PopulationIntegrator integrates that segment with CVODE instead
// (PopulationStats::closed_form_fallbacks).
#include "kinetics/population_ode.hpp"
#include "kinetics/population_rhs.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::kinetics {

enum class RestSegmentCheck { valid, hydration_saturates, flocs_exhausted, negative_state };
const char* rest_segment_check_name(RestSegmentCheck c);  // "valid", "hydration saturates", ...

struct RestSegmentValidity {
  RestSegmentCheck check = RestSegmentCheck::valid;
  double deviation_bound = 0.0;  // bound of the hydration moved differently from the ODE
  bool valid() const { return check == RestSegmentCheck::valid; }
};

inline constexpr double rest_segment_switch_margin = 50.0;  // K: thresholds K ε_s, K ε_f
inline constexpr double rest_segment_max_deviation = 1e-9;  // accepted deviation_bound

// s0: the state at the segment start (s0.t_s = t0); tau_s: the segment's duration (≥ 0) or the
// time into it. The switch scales are the ODE's defaults (PopulationRhsData: 1e-6).
RestSegmentValidity rest_segment_validity(const Rates& r, HydrationDraw draw,
                                          const PopulationState& s0, double tau_s);
// The state tau_s after s0 at rest (no validity check; t_s = s0.t_s + tau_s).
PopulationState rest_segment_state(const Rates& r, HydrationDraw draw, const PopulationState& s0,
                                   double tau_s);

namespace detail {
// The same on the integrators' state array y = (x_h, x_d mobile, x_f, x_i) with the RHS data
// (β, aN, draw, ε_s, ε_f) — the integrator's hot path, no conversions.
RestSegmentValidity rest_segment_validity(const PopulationRhsData& d, const double* y0,
                                          double tau_s);
void rest_segment_advance(const PopulationRhsData& d, const double* y0, double tau_s, double* y);
}  // namespace detail

}  // namespace thixodem::kinetics
