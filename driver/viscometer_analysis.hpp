#pragma once
// What the B-type viscometer test reads from a run (paper §3.1, §3.3): the protocol's speed
// levels, the steady torque of each level, and the hysteresis loop's area (Fig. 10).
//
// Protocol (§3.3): 0.5, 1, 2.5, 5, 10 rpm up, then 5, 2.5, 1, 0.5 rpm down. The 10 rpm level
// is the top of both curves: the up curve runs 0.5 → 10 over the up levels, the down curve
// 10 → 0.5 over the 10 rpm level and the down levels.
//
// Steady torque: the paper records "the stable angle value when the angle pointer reached the
// stable value". Here a level is steady when, over a trailing window of `window_angle_rad` of
// rotor rotation, the mean torque of its second half differs from that of its first half by at
// most `rel_tol` of the window's mean (a drift test at a fixed strain: in a frictional bed the
// torque follows the strain, not the time), once the rotor has turned at least
// `min_angle_rad` at this speed. The level's torque is the mean over that window, with its
// standard deviation. A level that reaches `max_window_s` of DEM time without that is reported
// as not steady, with the same statistics over its last window.
//
// Loop area: A_up and A_down by trapezoids over rpm between the lowest and the highest speed,
// in N·m·rpm; loop = A_up − A_down; in the paper's grid units, one grid = 50 µN·m × 0.5 rpm
// = 25 µN·m·rpm.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace thixodem::driver {

enum class SweepDirection { up, down };
const char* to_string(SweepDirection d);

struct SpeedLevel {
  double rpm = 0.0;
  SweepDirection direction = SweepDirection::up;
};

// 0.5, 1, 2.5, 5, 10 up; 5, 2.5, 1, 0.5 down.
std::vector<SpeedLevel> paper_protocol();
// From the up speeds (strictly increasing, > 0): the up levels, then the same speeds back down
// without the top one. std::invalid_argument for an empty list, a speed ≤ 0 or non-finite, or
// speeds that do not increase.
std::vector<SpeedLevel> up_down_protocol(std::span<const double> up_rpm);

struct SteadyCriterion {
  double min_angle_rad = 0.0;    // rotor turn at the level's speed before steadiness counts
  double window_angle_rad = 0.0; // trailing averaging window, rotor angle
  double rel_tol = 0.05;         // allowed drift between the window's halves, of its mean
  double max_window_s = 0.0;     // DEM time per level at most (0: no limit)
};

// Torque samples of one level, in time order, and the steadiness test on them.
class LevelTorqueSeries {
 public:
  LevelTorqueSeries(double omega_rad_s, SteadyCriterion criterion);
  // t_s: DEM time since the level started; torque_Nm: the rotor's torque about its axis.
  void add(double t_s, double torque_Nm);
  bool steady() const;           // the drift test passes on the trailing window
  bool time_is_up() const;       // max_window_s reached
  bool done() const { return steady() || time_is_up(); }
  double mean_Nm() const;        // over the trailing window (all samples if shorter)
  double std_Nm() const;
  double window_s() const;       // DEM time of the level so far
  std::size_t samples() const { return t_.size(); }

 private:
  std::size_t window_begin() const;  // first sample of the trailing window
  double omega_;
  SteadyCriterion c_;
  std::vector<double> t_, torque_;
};

struct LevelResult {
  double rpm = 0.0;
  SweepDirection direction = SweepDirection::up;
  double torque_Nm = 0.0;      // positive magnitude
  double torque_std_Nm = 0.0;
  double shear_rate_dem_per_s = 0.0;       // sample mean over the level's steady window
  double shear_rate_analytic_per_s = 0.0;  // 2ω (wide-gap estimate, a cross-check)
  double dem_window_s = 0.0;
  bool steady = false;
};

struct LoopAreas {
  double up_Nm_rpm = 0.0;
  double down_Nm_rpm = 0.0;
  double loop_Nm_rpm = 0.0;    // up − down
  double loop_grids = 0.0;     // loop / 25 µN·m·rpm
};
inline constexpr double paper_grid_Nm_rpm = 50e-6 * 0.5;

// The levels of one test, in protocol order (up levels then down levels; the highest up level
// is the down curve's start). std::invalid_argument when there is no up level or the speeds of
// a curve are not monotone.
LoopAreas loop_areas(std::span<const LevelResult> levels);
// Trapezoid area of a curve given as (rpm, torque) points in any order of rpm (sorted here).
double trapezoid_area(std::vector<std::pair<double, double>> points);

}  // namespace thixodem::driver
