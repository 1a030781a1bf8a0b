#pragma once
// Right-hand side and analytic Jacobian of the population ODE (audit A4), as plain functions
// on plain user data, shared by the CVODE integrator (population_ode.hpp) and the GSL one
// (gsl_crosscheck.hpp).
//
// State y = (x_h, x_d, x_f, x_i), all four integrated:
//   x_h  hydrated (clumped)       x_d  dispersed, Brownian-mobile
//   x_f  flocculated              x_i  dispersed by shear into an INERT pool (reflocculate = false;
//                                      it stays 0 when reflocculate = true)
// Reported "dispersed" = x_d + x_i (Eq 14 counts both). The right-hand sides sum to zero
// identically (every column of the Jacobian sums to 0), and BDF with Newton iteration conserves
// such a linear invariant to rounding, so x_h + x_d + x_f + x_i = 1 holds to ~1e-15 without
// deriving one fraction from the others — deriving x_f = 1 − x_h − x_d − x_i would lose tiny
// x_f values (flocs exhausted near saturation) in rounding. Outputs are projected (clamp, then
// renormalise the sum; population_ode.hpp).
//
//   dx_h/dt = h_f + h_d + h_i                                   (hydration, Eq 1)
//   dx_d/dt = −aN x_d|x_d| + r c(t) x_f⁺ − h_d                  (Eq 3 law; shear, Eqs 8–10)
//   dx_f/dt = +aN x_d|x_d| −   c(t) x_f⁺ − h_f
//   dx_i/dt = (1 − r) c(t) x_f⁺ − h_i
// with r = 1 (reflocculate) or 0, c(t) = κ γ̇(t)/cos θ_cm0 and the hydration terms
//   H   = β (1 − exp(−F/ε_s)),   F = x_f⁺ + x_d⁺ + x_i⁺ (free, unhydrated material; x⁺ = max(x,0))
//   h_• = H w_• / W,  w_f = x_f⁺, w_d = δ x_d⁺, w_i = δ x_i⁺, W = w_f + w_d + w_i
//   δ   = exp(−x_f⁺/ε_f)  ("flocculated" draw, default)   or   δ = 1  ("proportional" draw)
// H is exactly Eq 1's rate β (exp(−F/ε_s) < 1e-16 for F > 37 ε_s) until the free material runs
// out; then hydration stops smoothly within ε_s/β (≈ 0.01 s), so x_h → 1 and never beyond
// (audit D2: saturation). "flocculated": hydration takes flocs only (δ = 0 to rounding while
// x_f > 37 ε_f) — this reproduces Eqs 1/3/4 at rest — and turns smoothly to the dispersed pools
// once the flocs are exhausted; "proportional": h_f : h_d : h_i = x_f : x_d : x_i.
// ε_s = ε_f = 1e-6 (saturation_scale, floc_switch_scale): small enough to change nothing
// before saturation, large enough that both switches are smooth on the integrator's scale (a
// sharp switch is a near-kink that BDF steps and its dense output overshoot into negatives).
// −aN x_d|x_d| equals −aN x_d² for x_d ≥ 0 and makes 0 attractive from both sides, so a tiny
// negative excursion of the integrator decays instead of blowing up.
#include "kinetics/schedule.hpp"

namespace thixodem::kinetics {

enum class HydrationDraw { flocculated, proportional };

inline constexpr int population_dim = 4;  // (x_h, x_d, x_f, x_i)

struct PopulationRhsData {
  double beta_per_s = 0.0;
  double aN_per_s = 0.0;
  double kappa_over_cos = 0.0;
  bool reflocculate = true;
  bool proportional_draw = false;     // HydrationDraw::proportional
  double saturation_scale = 1e-6;     // ε_s
  double floc_switch_scale = 1e-6;    // ε_f
  // The segment being integrated: c(t) = kappa_over_cos · segment->shear_rate_at(t − segment_start_s);
  // nullptr = rest.
  const Segment* segment = nullptr;
  double segment_start_s = 0.0;
  // Hot-path shortcut for a constant shear rate, set together with `segment` by the schedule walk
  // (set_segment): c(t) = c_constant_per_s, with no call into Segment (no std::function test, no
  // ramp arithmetic). Left false, c(t) comes from `segment` as above.
  bool shear_constant = false;
  double c_constant_per_s = 0.0;
  // Counters (mutable through the non-const pointer the integrators hold).
  long rhs_evals = 0;
  long jac_evals = 0;
};

double shear_c_per_s(const PopulationRhsData& d, double t_s);
// Points d at segment g starting at t_start_s (or at no segment: nullptr) and sets the constant-
// shear shortcut when g's shear rate is constant (bit-identical c: the ramp of a constant
// segment is start + w·0).
void set_segment(PopulationRhsData& d, const Segment* g, double t_start_s);
// ydot = f(t, y).
void population_rhs(const PopulationRhsData& d, double t_s, const double* y, double* ydot);
// J[i*4 + j] = ∂f_i/∂y_j (row-major), exact derivative of population_rhs (where x⁺ kinks at
// x = 0: the derivative of the branch x ≤ 0, which is where an exactly-zero pool stays).
void population_jacobian(const PopulationRhsData& d, double t_s, const double* y, double* J);


}  // namespace thixodem::kinetics
