#include "kinetics/rest_state.hpp"

#include <cmath>

namespace thixodem::kinetics {

double x_h_eq1(const Rates& r, double t_s) { return r.beta_per_s * t_s; }

double x_d_eq3(const Rates& r, double t_s) {
  return r.x_d0 / (1.0 + r.aN_per_s * r.x_d0 * t_s);
}

double x_f_eq4(const Rates& r, double t_s) {
  // 1 − βt − x_d0/(1+z) rewritten as (1 − x_d0) + x_d0·z/(1+z) − βt: no subtraction of two
  // numbers close to 1 when z → 0 (audit D4).
  const double z = r.aN_per_s * r.x_d0 * t_s;
  return (1.0 - r.x_d0) + r.x_d0 * z / (1.0 + z) - r.beta_per_s * t_s;
}

double dx_f_eq4_dt(const Rates& r, double t_s) {
  const double z = r.aN_per_s * r.x_d0 * t_s;
  return r.x_d0 * r.x_d0 * r.aN_per_s / ((1.0 + z) * (1.0 + z)) - r.beta_per_s;
}

double x_d_eq3_printed(const Rates& r) {
  const double three_eta = 3.0 * r.eta_Pa_s;
  return three_eta * r.x_d0 / (8.0 * r.kT_J * r.N_d0 + three_eta);
}

RestState rest_state(const Rates& r, double t_s) {
  RestState s;
  s.t_s = t_s;
  s.x_h_raw = x_h_eq1(r, t_s);
  s.x_d_raw = x_d_eq3(r, t_s);
  s.x_f_raw = x_f_eq4(r, t_s);
  s.x_h = s.x_h_raw;
  s.x_d = s.x_d_raw;
  s.x_f = s.x_f_raw;
  if (s.x_h_raw >= 1.0) {
    // Raw Eq 1 exceeds N after t_i / f(T): every particle is hydrated.
    s.x_h = 1.0;
    s.x_d = 0.0;
    s.x_f = 0.0;
    s.clamped = true;
    s.clamp = RestClamp::hydration_saturated;
  } else if (s.x_f_raw < 0.0) {
    // Flocs exhausted; what is left unhydrated is dispersed.
    s.x_f = 0.0;
    s.x_d = 1.0 - s.x_h;
    s.clamped = true;
    s.clamp = RestClamp::flocculated_exhausted;
  }
  return s;
}

RestState rest_state(const KineticParameters& p, double t_s) { return rest_state(derive_rates(p), t_s); }

}  // namespace thixodem::kinetics
