#pragma once
// The B-type viscometer test as a sequence of work units (paper §3.1, §3.3; docs/COUPLING.md):
//
//   for each test k, starting rest_min[k] after mixing (the paper's rest time t0, §3.1):
//     rest (kinetics only) up to the test's start, reclassification
//     for each speed level l of the protocol (0.5 … 10 … 0.5 rpm):
//       the rotor at the level's speed (at least [protocol] dem_min_rpm: then the strain
//       rates are scaled back to the level's speed and the kinetics advance by the strain's
//       physical time); macro steps (DEM + shear rate + kinetics + topology) until the torque
//       is steady (driver/viscometer_analysis.hpp), the level's DEM time is up, or the rotor
//       has turned as far as the level's physical duration turns it; then the rest of that
//       duration in the kinetics alone, at the level's measured shear rate
//     the rotor stops; the loop's areas
//
// ViscometerRun::next() does ONE unit (a rest, a macro step, or the end of a level) and
// returns its time-series row, so that the caller (the command) writes outputs, checkpoints
// and honours stop requests between any two units; progress() is everything a restart needs
// besides the world, the bonds, the clumps and the kinetic state (CoupledSample), so a run
// restarted from a checkpoint continues bit for bit.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "driver/coupled_sample.hpp"
#include "driver/viscometer_analysis.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

// What kind of unit a row comes from.
enum class UnitKind : int { rest = 0, macro_step = 1, level_end = 2 };

struct ViscometerRow {
  UnitKind kind = UnitKind::rest;
  int test = 0, level = -1;           // level −1: a rest
  double rest_min = 0.0, rpm = 0.0;
  double dem_rpm = 0.0;               // the DEM's rotor speed (≥ rpm: [protocol] dem_min_rpm)
  SweepDirection direction = SweepDirection::up;
  double torque_Nm = 0.0;             // rotor torque about its axis, mean over the unit's samples
  double shear_rate_analytic_per_s = 0.0;  // 2ω
  MacroRecord macro;
};
std::vector<std::string> viscometer_row_columns();
std::vector<double> viscometer_row_values(const ViscometerRow& r);

struct TestResult {
  double rest_min = 0.0;
  double t_start_min = 0.0;  // time since mixing at the test's start
  std::vector<LevelResult> levels;
  LoopAreas areas;
};

// Where the run is: resumable between any two units.
struct ViscometerProgress {
  int test = 0;
  int level = -1;                 // −1: the test's rest comes next
  bool in_level = false;          // a level has begun (its samples below)
  std::vector<double> level_t, level_torque;    // the level's torque samples (t since its start)
  std::vector<double> level_macro_end_t, level_macro_rate;  // its macro steps' ends and γ̇
  double level_start_dem_s = 0.0;
  double level_physical_s = 0.0;  // physical time the level's macro steps advanced
  std::vector<LevelResult> levels_done;   // of the current test
  std::vector<TestResult> tests_done;
  bool finished = false;
};

class ViscometerRun {
 public:
  // `sample` holds the settled, initialised world with the bonds and clumps registered.
  // `rotor_set`: the rotor's wall set in the world. std::invalid_argument when a test would
  // start before the one before it ends (the scene reader checks it with file/line/key).
  ViscometerRun(const io::CoupledScene& scene, CoupledSample& sample, std::size_t rotor_set);

  bool finished() const { return p_.finished; }
  // Does the next unit and returns its row. std::logic_error when finished.
  ViscometerRow next();
  const ViscometerProgress& progress() const { return p_; }
  void restore(const ViscometerProgress& p) { p_ = p; }
  // Steps of one macro step and between two torque samples, for the world's time step now.
  std::uint64_t macro_steps_now() const;
  std::uint64_t sample_every_steps() const;
  const std::vector<SpeedLevel>& protocol() const { return levels_; }
  // Start of test k, min after mixing (= rest_min[k]).
  double test_start_min(int k) const;

 private:
  ViscometerRow rest_unit();
  ViscometerRow macro_unit();
  ViscometerRow level_end_unit();
  ViscometerRow level_row(UnitKind kind) const;  // a row of the current level, its fields set
  double omega_of(int level) const;      // the level's speed (rad/s)
  double dem_rpm_of(int level) const;    // the speed the DEM turns it at: ≥ [protocol] dem_min_rpm
  double dem_omega_of(int level) const;  // the same in rad/s

  const io::CoupledScene& scene_;
  CoupledSample& sample_;
  std::size_t rotor_;
  std::vector<SpeedLevel> levels_;
  SteadyCriterion steady_;
  ViscometerProgress p_;
};

}  // namespace thixodem::driver
