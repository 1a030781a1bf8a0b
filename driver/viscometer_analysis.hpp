#pragma once
// What the B-type viscometer test reads from a run (paper §3.1, §3.3): the protocol's speed
// levels, the steady torque of each level, and the hysteresis loop's area (Fig. 10).
//
// Protocol (§3.3): 0.5, 1, 2.5, 5, 10 rpm up, then 5, 2.5, 1, 0.5 rpm down. The 10 rpm level
// is the top of both curves: the up curve runs 0.5 → 10 over the up levels, the down curve
// 10 → 0.5 over the 10 rpm level and the down levels.
//
// Steady torque: the paper records "the stable angle value when the angle pointer reached the
// stable value". Two tests, both at a fixed strain (in a frictional bed the torque follows the
// rotor's turn, not the time), both only once the rotor has turned `min_angle_rad` at this
// speed (the warm-up after a speed change, discarded):
// * drift: over a trailing window of `window_angle_rad` of rotor rotation, the mean torque of
//   its second half differs from that of its first half by at most `rel_tol` of the window's
//   mean. The level's torque is the mean over that window.
// * sem: the torque of a sheared bed is a correlated noise (stick–slip events a few degrees
//   long, ±20 % sample to sample), which a drift test over a short window takes for steady.
//   This test is the steady-state output analysis of simulation (sequential batch means: Law,
//   Simulation Modeling and Analysis, §9.5): every sample after the warm-up is averaged; the
//   samples fall into consecutive batches of `batch_angle_rad` of rotation (longer than the
//   noise's correlation, so the batch means are nearly independent), and the level is steady
//   once there are at least `min_batches` full batches and the standard error of the mean
//   (the batch means' standard deviation / √batches) is at most `rel_tol` of the mean. A drift
//   still going on inflates the batches' spread, so the test waits for it. A sequential test
//   stops when the estimate happens to be low; with 5 batches mean ± 2 standard errors held
//   the true mean of correlated noise 86 % of the time, with 10 (the default) above 88 %
//   (tests/coupled/test_viscometer_analysis.cpp).
// * whole: the sem test's statistics, but the level never ends early: it ends when the rotor has
//   turned as far as the level's physical duration turns it (the caller's rule) or at
//   `max_window_s`; `steady` then says whether the standard error is within `rel_tol`. It is
//   the protocol itself, the reference the shorter windows are measured against (a shorter
//   level also hands the next one another bed: bench/RESULTS.md "whole levels").
// The level's torque is the test's mean, with the standard deviation of the samples in it and
// the standard error of that mean (batch means of `batch_angle_rad` over the same samples; NaN
// with fewer than two full batches). A level that reaches `max_window_s` of DEM time without
// passing its test is reported as not steady, with the same statistics.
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

enum class SteadyTest { drift, sem, whole };
const char* to_string(SteadyTest t);

struct SteadyCriterion {
  SteadyTest test = SteadyTest::drift;
  double min_angle_rad = 0.0;    // rotor turn at the level's speed before steadiness counts
  double window_angle_rad = 0.0; // drift: the trailing averaging window, rotor angle
  double batch_angle_rad = 0.0;  // sem: one batch, rotor angle (both: the standard error's; drift: 0 = none)
  std::size_t min_batches = 10;   // sem: full batches before the test may pass
  double rel_tol = 0.05;         // drift: between the window's halves; sem: standard error; of the mean
  double max_window_s = 0.0;     // DEM time per level at most (0: no limit)
};

// Torque samples of one level, in time order, and the steadiness test on them.
class LevelTorqueSeries {
 public:
  LevelTorqueSeries(double omega_rad_s, SteadyCriterion criterion);
  // t_s: DEM time since the level started; torque_Nm: the rotor's torque about its axis.
  void add(double t_s, double torque_Nm);
  bool steady() const;           // the criterion's test passes
  bool time_is_up() const;       // max_window_s reached
  bool done() const { return (c_.test != SteadyTest::whole && steady()) || time_is_up(); }
  double mean_Nm() const;        // over the averaging window (all samples if none yet)
  double std_Nm() const;         // of the samples in the averaging window
  double sem_Nm() const;         // standard error of mean_Nm() by batch means (NaN: < 2 batches)
  double window_s() const;       // DEM time of the level so far
  std::size_t samples() const { return t_.size(); }
  // The averaging window: samples [first, end). drift: the trailing window; sem: from the end
  // of the warm-up to the end of the last full batch.
  struct Window {
    std::size_t first = 0, end = 0;
    std::size_t batches = 0;     // full batches of batch_angle_rad in it
    double begin_s = 0.0, end_s = 0.0;  // the DEM times it spans (since the level started)
  };
  Window window() const;

 private:
  std::size_t window_begin() const;  // first sample of the trailing window
  std::size_t index_at(double t_s) const;  // first sample at or after t_s
  // Batch means over [first, end) with batches of batch_angle_rad from t_first_s.
  std::vector<double> batch_means(std::size_t first, std::size_t end, double t_first_s) const;
  double omega_;
  SteadyCriterion c_;
  std::vector<double> t_, torque_;
};

struct LevelResult {
  double rpm = 0.0;
  SweepDirection direction = SweepDirection::up;
  double torque_Nm = 0.0;      // positive magnitude
  double torque_std_Nm = 0.0;
  double torque_sem_Nm = 0.0;  // standard error of torque_Nm (NaN: too short a window to say)
  double dem_rpm = 0.0;        // the speed the DEM turned the rotor at (≥ rpm: [protocol] dem_min_rpm)
  double shear_rate_dem_per_s = 0.0;       // sample mean over the level's averaging window, at rpm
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
