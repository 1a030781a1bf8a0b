#include "kinetics/shear_closed_forms.hpp"

#include <cmath>
#include <stdexcept>

#include "kinetics/rest_state.hpp"

namespace thixodem::kinetics {

namespace {

void check_point(double t0_s, double tstar_s, double shear_rate_per_s) {
  if (!(std::isfinite(t0_s) && t0_s >= 0.0))
    throw std::invalid_argument("t0_s: rest time must be finite and >= 0 s");
  if (!(std::isfinite(tstar_s) && tstar_s >= 0.0))
    throw std::invalid_argument("tstar_s: shearing time must be finite and >= 0 s");
  if (!(std::isfinite(shear_rate_per_s) && shear_rate_per_s >= 0.0))
    throw std::invalid_argument("shear_rate_per_s: must be finite and >= 0 1/s");
}

ShearClosedForm clamp_to_rest(double raw, double x_f_t0) {
  ShearClosedForm s;
  s.x_fa_raw = raw;
  s.x_f_t0 = x_f_t0;
  s.x_fa = raw;
  if (!(raw >= 0.0)) {  // also catches NaN
    s.x_fa = 0.0;
    s.clamped = true;
  } else if (raw > x_f_t0) {
    s.x_fa = x_f_t0;
    s.clamped = true;
  }
  return s;
}

}  // namespace

double eq11_rhs(const Rates& r, double t0_s, double tstar_s, double shear_rate_per_s,
                bool clamp_rest_nonnegative) {
  double x_rest = x_f_eq4(r, t0_s + tstar_s);
  if (clamp_rest_nonnegative && x_rest < 0.0) x_rest = 0.0;
  return -r.c_per_s(shear_rate_per_s) * x_rest;
}

ShearClosedForm eq12_exact(const Rates& r, double t0_s, double tstar_s, double shear_rate_per_s) {
  check_point(t0_s, tstar_s, shear_rate_per_s);
  const double c = r.c_per_s(shear_rate_per_s);
  const double b = r.beta_per_s;
  const double aNd0 = r.aN_per_s * r.x_d0;  // a·N_d0 in 1/s
  // ∫_0^t* x_f^rest(t0+s) ds = t*(1 − βt0 − βt*/2) − τ_B ln(U/L), U/L = 1 + aN_d0 t*/(1 + aN_d0 t0)
  const double brownian = std::log1p(aNd0 * tstar_s / (1.0 + aNd0 * t0_s)) / r.aN_per_s;
  const double integral = tstar_s * (1.0 - b * t0_s - 0.5 * b * tstar_s) - brownian;
  const double raw = x_f_eq4(r, t0_s) - c * integral;
  return clamp_to_rest(raw, rest_state(r, t0_s).x_f);
}

ShearClosedForm eq12_printed(const Rates& r, double t0_s, double tstar_s, double shear_rate_per_s) {
  check_point(t0_s, tstar_s, shear_rate_per_s);
  // Every quantity in the reading's own units, term by term as printed (audit A2).
  const double T = r.time_unit_s;
  const double t0 = t0_s / T;
  const double ts = tstar_s / T;
  const double beta = r.beta_per_s * T;
  const double C = r.c_per_s(shear_rate_per_s) * T;  // λ γ̇0 / (A_m cos θ_cm0)
  const double N = r.N;
  const double Nd0 = r.N_d0;
  const double kT8 = 8.0 * r.kT_J;
  const double eta3 = 3.0 * r.eta_Pa_s;
  const double bracket = N * ts - beta * t0 * ts - beta * ts * ts / 2.0 -
                         (eta3 * Nd0 / N) / (kT8 * Nd0) * std::log(kT8 * Nd0 * ts + eta3 + kT8 * Nd0 * t0);
  const double rest = N * (1.0 - beta * t0 - (eta3 * Nd0 / N) / (kT8 * Nd0 * t0 + eta3));
  const double lower = C * (eta3 * Nd0 / N) / kT8 * std::log(kT8 * Nd0 * t0 + eta3);
  const double N_fa = -C * bracket + rest - lower;
  return clamp_to_rest(N_fa / N, rest_state(r, t0_s).x_f);
}

ShearClosedForm eq10_exponential(const Rates& r, double t0_s, double tstar_s,
                                 double shear_rate_per_s) {
  check_point(t0_s, tstar_s, shear_rate_per_s);
  const RestState rest = rest_state(r, t0_s);
  ShearClosedForm s = clamp_to_rest(rest.x_f_raw * std::exp(-r.c_per_s(shear_rate_per_s) * tstar_s),
                                    rest.x_f);
  return s;
}

ShearClosedForm eq12_exact(const KineticParameters& p, double t0_s, double tstar_s,
                           double shear_rate_per_s) {
  return eq12_exact(derive_rates(p), t0_s, tstar_s, shear_rate_per_s);
}
ShearClosedForm eq12_printed(const KineticParameters& p, double t0_s, double tstar_s,
                             double shear_rate_per_s) {
  return eq12_printed(derive_rates(p), t0_s, tstar_s, shear_rate_per_s);
}
ShearClosedForm eq10_exponential(const KineticParameters& p, double t0_s, double tstar_s,
                                 double shear_rate_per_s) {
  return eq10_exponential(derive_rates(p), t0_s, tstar_s, shear_rate_per_s);
}

}  // namespace thixodem::kinetics
