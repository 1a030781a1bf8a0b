#pragma once
// Rest-state closed forms (Eqs 1, 3, 4) as fractions x_• = N_•/N at the elapsed time t after
// mixing (seconds; the unit reading is already inside Rates).
//
//   Eq 1  x_h = β t                                   (hydrated / chemically clumped)
//   Eq 3  x_d = x_d0 / (1 + aN x_d0 t)                (dispersed; WITH the time factor the
//                                                      printed Eq 3 lost, audit A1)
//   Eq 4  x_f = 1 − x_h − x_d, written without cancellation near t → 0 (audit D4):
//         x_f = (1 − x_d0) + x_d0 · z/(1+z) − β t,   z = aN x_d0 t
//
// Clamp after setting (audit D2): once β t ≥ 1 hydration has consumed every particle, so
// x_h = 1, x_d = x_f = 0 (hydration_saturated). If β t < 1 but x_f < 0 (the last x_d of the
// material hydrates), x_f = 0 and x_d = 1 − x_h (flocculated_exhausted: hydration takes flocs
// first, then dispersed particles, like the ODE's default hydration draw). Raw values are kept.
#include "kinetics/parameters.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::kinetics {

enum class RestClamp { none, hydration_saturated, flocculated_exhausted };

struct RestState {
  double t_s = 0.0;
  double x_h = 0.0, x_d = 1.0, x_f = 0.0;              // clamped, sum = 1
  double x_h_raw = 0.0, x_d_raw = 1.0, x_f_raw = 0.0;  // Eqs 1/3/4 as they come
  bool clamped = false;
  RestClamp clamp = RestClamp::none;
};

double x_h_eq1(const Rates& r, double t_s);          // raw Eq 1 (may exceed 1)
double x_d_eq3(const Rates& r, double t_s);          // Eq 3 with its time factor
double x_f_eq4(const Rates& r, double t_s);          // raw Eq 4, cancellation-free
double dx_f_eq4_dt(const Rates& r, double t_s);      // d x_f^rest / dt, 1/s (raw)
// The printed, time-less Eq 3: N_d/N = (3η N_d0/N) / (8kT N_d0 + 3η), with kT, η, N in the
// reading's units. A constant (it equals Eq 3 with t = 1 s in si, t = 1 min in paper_table:
// 0.1563 / 0.7309 for the paper's series); offered only for comparison, never used.
double x_d_eq3_printed(const Rates& r);

RestState rest_state(const Rates& r, double t_s);
RestState rest_state(const KineticParameters& p, double t_s);

}  // namespace thixodem::kinetics
