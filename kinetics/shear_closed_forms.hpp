#pragma once
// Closed forms for the flocculated fraction x_fa = N_fa/N after t* seconds of shear at the
// constant rate γ̇0 that starts after a rest of t0 seconds from mixing (Eqs 10, 11, 12).
// c = κ γ̇0 / cos θ_cm0 (Rates::c_per_s).
//
//   Eq 10 (exponential):   x_fa = x_f(t0) · exp(−c t*)
//   Eq 12 exact (the true integral of Eq 11, audit A2; default):
//         x_fa = x_f(t0) − c · [ t*(1 − β t0 − β t*/2) − tau_B · log1p(aN x_d0 t* / (1 + aN x_d0 t0)) ]
//   Eq 12 printed: the paper's formula term by term, with N, η, kT, t, β and c in the selected
//         reading's units (t in s or min). It keeps ln of a dimensional quantity, lacks the factor
//         N on its β terms and its log coefficients differ (audit A2 table), so it depends on
//         the unit system and violates its own initial condition.
//
// Every result is clamped to [0, x_f(t0)] (x_f(t0) = clamped rest state), the raw value kept and
// the clamp flagged (audit D3: Eq 12 is negative at t0 = 0 and beyond t* ≈ 1/c).
// Inputs: t0_s ≥ 0, tstar_s ≥ 0, shear_rate_per_s ≥ 0; otherwise std::invalid_argument.
#include "kinetics/parameters.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::kinetics {

struct ShearClosedForm {
  double x_fa = 0.0;       // clamped to [0, x_f(t0)]
  double x_fa_raw = 0.0;   // as the formula gives it
  double x_f_t0 = 0.0;     // the upper clamp bound (rest state at t0, clamped)
  bool clamped = false;
};

ShearClosedForm eq12_exact(const Rates& r, double t0_s, double tstar_s, double shear_rate_per_s);
ShearClosedForm eq12_printed(const Rates& r, double t0_s, double tstar_s, double shear_rate_per_s);
ShearClosedForm eq10_exponential(const Rates& r, double t0_s, double tstar_s,
                                 double shear_rate_per_s);

// The right-hand side of Eq 11 in fractions, d x_fa / dt* = −c · x_f^rest(t0 + t*), 1/s.
// clamp_rest_nonnegative: use max(x_f^rest, 0) (audit D2: past saturation the raw RHS changes
// sign and shear would create flocs). The closed forms integrate the raw RHS.
double eq11_rhs(const Rates& r, double t0_s, double tstar_s, double shear_rate_per_s,
                bool clamp_rest_nonnegative = false);

// Convenience overloads (derive the rates each call).
ShearClosedForm eq12_exact(const KineticParameters& p, double t0_s, double tstar_s,
                           double shear_rate_per_s);
ShearClosedForm eq12_printed(const KineticParameters& p, double t0_s, double tstar_s,
                             double shear_rate_per_s);
ShearClosedForm eq10_exponential(const KineticParameters& p, double t0_s, double tstar_s,
                                 double shear_rate_per_s);

}  // namespace thixodem::kinetics
