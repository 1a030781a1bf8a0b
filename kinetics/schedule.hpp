#pragma once
// A piecewise history of rest and shear after mixing: the viscometer's speed steps, a truck's
// wait-then-agitate, a printed layer's rest. The population ODE is re-initialised at every
// segment boundary (the shear rate is discontinuous there).
#include <functional>
#include <string>
#include <vector>

namespace thixodem::kinetics {

struct Segment {
  std::string label;                    // "rest", "10 rpm up", ... (for tables)
  double duration_s = 0.0;              // > 0
  double shear_rate_start_per_s = 0.0;  // shear rate at the segment start, 1/s (0 = rest)
  double shear_rate_end_per_s = 0.0;    // at the end; linear ramp in between (= start: constant)
  // Optional programmatic override: shear rate as a function of the time since the segment
  // start (s). When set, it replaces the linear ramp.
  std::function<double(double)> shear_rate_of_time;

  bool is_rest() const {
    return !shear_rate_of_time && shear_rate_start_per_s == 0.0 && shear_rate_end_per_s == 0.0;
  }
  double shear_rate_at(double t_since_start_s) const {
    if (shear_rate_of_time) return shear_rate_of_time(t_since_start_s);
    if (duration_s <= 0.0) return shear_rate_start_per_s;
    const double w = t_since_start_s / duration_s;
    return shear_rate_start_per_s + w * (shear_rate_end_per_s - shear_rate_start_per_s);
  }
};

// Segments follow each other from t_start_s (the elapsed time after mixing, s; 0 = right after
// mixing with N_d = N_d0, N_f = N_h = 0).
struct Schedule {
  double t_start_s = 0.0;
  std::vector<Segment> segments;
  double t_end_s() const {
    double t = t_start_s;
    for (const auto& s : segments) t += s.duration_s;
    return t;
  }
};

}  // namespace thixodem::kinetics
