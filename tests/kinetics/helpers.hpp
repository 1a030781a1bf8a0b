#pragma once
// Small helpers shared by the kinetics tests.
#include <cmath>
#include <string>

#include "kinetics/paper_series.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"
#include "kinetics/schedule.hpp"

namespace kin = thixodem::kinetics;

inline kin::Rates series_rates(int series, kin::UnitReading u = kin::UnitReading::si, double T_C = 20.0) {
  kin::KineticParameters p = kin::paper_series(series);
  p.units = u;
  p.T_C = T_C;
  return kin::derive_rates(p);
}

inline kin::Segment constant_segment(double duration_s, double shear_rate_per_s,
                                     std::string label = "") {
  kin::Segment s;
  s.label = std::move(label);
  s.duration_s = duration_s;
  s.shear_rate_start_per_s = shear_rate_per_s;
  s.shear_rate_end_per_s = shear_rate_per_s;
  return s;
}

inline double rel_diff(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

inline bool state_is_physical(const kin::PopulationState& s, double sum_tol = 1e-12) {
  auto ok = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  return ok(s.x_h) && ok(s.x_d) && ok(s.x_f) && ok(s.x_d_inert) && s.x_d_inert <= s.x_d + 1e-300 &&
         std::fabs(s.x_h + s.x_d + s.x_f - 1.0) <= sum_tol;
}
