#pragma once
// Exact solution of the population ODE (population_rhs.hpp, audit A4) over a segment of
// CONSTANT shear (c = κ γ̇ / cos θ_cm0 > 0) with reflocculation and the flocculated hydration
// draw, from any state. PopulationIntegrator uses it, when PopulationOptions::closed_form_shear
// is set (opt-in), for such segments and the output times inside them; CVODE otherwise.
//
// While the flocs stay ≫ ε_f and the free material ≫ ε_s (the same regime as rest_segment.hpp)
// hydration takes exactly β from the flocs, the inert pool rests (x_i = x_i0), x_h = x_h0 + β τ,
// and S = x_d + x_f = S0 − β τ. The Brownian pool then obeys a Riccati equation
//     dx_d/dτ = −aN x_d² − c x_d + c (S0 − β τ).
// With p = aN x_d + c/2 it reads p' = q(τ) − p², q(τ) = c²/4 + aN c S(τ) = q0 − B τ, B = aN c β,
// and p = v'/v linearises it: v'' = (q0 − B τ) v, Airy's equation in ξ = (q0 − B τ)/B^{2/3}:
//     v = α Ai(ξ) + γ Bi(ξ),   p = −B^{1/3} (α Ai'(ξ) + γ Bi'(ξ)) / (α Ai(ξ) + γ Bi(ξ)).
// Evaluated with the exponentially scaled Airy functions of GSL (a = Ai e^ζ, b = Bi e^−ζ,
// ζ = (2/3) ξ^{3/2}; ξ is 10¹–10⁵ here, where Ai and Bi themselves under/overflow):
//     p = −B^{1/3} (a' + ρ b') / (a + ρ b),   ρ(τ) = ρ0 e^{2(ζ − ζ0)},
//     ρ0 = −(p0 a0 + B^{1/3} a0') / (p0 b0 + B^{1/3} b0')                 (from x_d0),
//     ζ − ζ0 = (2/3) Δξ (ξ² + ξ ξ0 + ξ0²)/(ξ^{3/2} + ξ0^{3/2}),  Δξ = −B^{1/3} τ  (no cancellation:
//     Δξ is never formed as ξ − ξ0, whose rounding at ξ0 ~ 1e4 would cost 1e-10 in x_d).
// x_d = (p − c/2)/aN, x_f = S − x_d. The Ai branch is the quasi-steady state p ≈ √q (aN x_d² ≈
// c x_f, audit D5); the Bi part is the transient towards it, decaying as e^{−2√q τ}.
//
// Validity (shear_segment_validity), thresholds K ε with K = 50 as for rests:
//  * not_applicable: no reflocculation (shear feeds the inert pool: x_f involves exponential
//    integrals — CVODE), proportional draw (the draw adds −β x_d/F: not Airy), a ramp or a
//    function of time, c ≤ 0 (a rest: rest_segment.hpp), aN ≤ 0 or β ≤ 0 (degenerate).
//  * negative_state: a negative fraction at the start.
//  * hydration_saturates: the free material at the segment end < K ε_s.
//  * flocs_exhausted: x_f0 < K ε_f, or the lower bound of x_f over the segment,
//    S_end − x_d,max, below K ε_f. x_d,max = (max(p0, √q0) − c/2)/aN: q decreases, so p can
//    never rise above max(p0, √q0) (p' = q − p² < 0 there).
//  * ill_conditioned: c > 1e3 aN — x_d = (p − c/2)/aN loses digits to the cancellation
//    (absolute error ≈ 1e-16 c/(2 aN)); CVODE then.
//  * deviation_bound: β τ (min(1, e^{−x_f,min/ε_f}/x_f,min) + e^{−F_end/ε_s}), a bound of the
//    hydration the closed form moves differently from the ODE (≤ 4e-18 β τ when valid).
// Accuracy against CVODE at rtol 1e-13 (test "closed-form shear segment equals CVODE ..."):
// 1e-15 (0.5 rpm) to 2e-13 on the viscometer levels and at 10–100 1/s, 4e-13 at 1e3 1/s,
// 9e-13 for κ×1000 at 1e3 1/s (x_d from 3e-4 to 0.9 within 0.1 s); against the β → 0 limit
// (tanh solution of the constant-coefficient Riccati equation) 4e-14 relative.
#include "kinetics/population_ode.hpp"
#include "kinetics/population_rhs.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::kinetics {

enum class ShearSegmentCheck {
  valid, not_applicable, negative_state, hydration_saturates, flocs_exhausted, ill_conditioned
};
const char* shear_segment_check_name(ShearSegmentCheck c);  // "valid", "not applicable", ...

struct ShearSegmentValidity {
  ShearSegmentCheck check = ShearSegmentCheck::valid;
  double deviation_bound = 0.0;  // bound of the hydration moved differently from the ODE
  bool valid() const { return check == ShearSegmentCheck::valid; }
};

inline constexpr double shear_segment_max_c_over_aN = 1e3;  // ill-conditioned beyond

// s0: the state at the segment start; shear_rate_per_s: the segment's constant γ̇ (1/s); tau_s:
// its duration (≥ 0). options: reflocculate and hydration_draw decide applicability.
ShearSegmentValidity shear_segment_validity(const Rates& r, const PopulationOptions& options,
                                            const PopulationState& s0, double shear_rate_per_s,
                                            double tau_s);
// The state tau_s after s0 under constant shear (reflocculation, flocculated draw; no validity
// check beyond throwing std::invalid_argument for c ≤ 0, aN ≤ 0, β ≤ 0 or tau_s < 0).
PopulationState shear_segment_state(const Rates& r, const PopulationState& s0,
                                    double shear_rate_per_s, double tau_s);

namespace detail {
// The solution prepared at the segment start (4 Airy evaluations), then evaluated at any τ in
// the segment (4 more each) — the integrator's hot path.
struct ShearSegmentSolution {
  double aN = 0.0, beta = 0.0, c = 0.0;
  double B13 = 0.0;          // B^{1/3}
  double xi0 = 0.0, rho0 = 0.0;
  double S0 = 0.0, x_h0 = 0.0, x_i0 = 0.0;
};
// Checks validity over [0, tau_s] for the RHS data's constant shear (d.c_constant_per_s) and
// fills sol when valid. reflocculate / proportional draw from d.
ShearSegmentValidity prepare_shear_segment(const PopulationRhsData& d, const double* y0,
                                           double tau_s, ShearSegmentSolution& sol);
void shear_segment_advance(const ShearSegmentSolution& sol, double tau_s, double* y);
}  // namespace detail

}  // namespace thixodem::kinetics
