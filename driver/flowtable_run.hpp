#pragma once
// The flow-table test of `thixodem run` (paper §3.1–3.2, Figs 2–3, Table 1; docs/COUPLING.md §8).
//
//   fill + settle the cone on the table (DEM; cached on disk, once for all test times)
//   for each test time rest_min[k] — a FRESH sample from the settled fill (the paper fills a
//   new cone for each test):
//     rest (kinetics only, DEM frozen) from mixing to rest_min[k], reclassification
//     lift: the cone rises at lift_speed to lift_height, macro steps (DEM + shear rate +
//           kinetics + topology + Eqs 16–17) as in the viscometer
//     drops (optional, [drops] count > 0): the table rises by height_mm and falls back, once
//           per period_s, macro steps
//     spread: macro steps until the kinetic energy is below [spread] kinetic_energy_ratio ×
//           Σ m g r̄ (at least min_s after the lift and drops; at most max_s: came_to_rest =
//           false), then the spread is measured (driver/flowtable_analysis.hpp)
//
// FlowTableTest does ONE unit (the rest, or one macro step) per next() and returns its row, so
// the caller writes outputs, checkpoints and honours stops between any two units; its
// progress() is what a restart needs besides the world, the bonds, the clumps and the kinetic
// state (CoupledSample).
//
// run_flow_table() is the in-process API (a calibration calls it many times): deterministic for
// a given scene text and thread count (seeded fill, cost balance), no global state, and without
// an output directory it writes no file at all (the settle cache, when [settle] cache = "on",
// excepted: it is keyed by every settle input and shared).
#include <array>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "driver/coupled_sample.hpp"
#include "driver/coupled_section.hpp"
#include "driver/flowtable_analysis.hpp"
#include "driver/flowtable_sample.hpp"
#include "driver/settle.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

enum class FlowPhase : int { rest = 0, lift = 1, drops = 2, spread = 3, done = 4 };
const char* to_string(FlowPhase p);

// One unit's row of the spread's time series (DIR/rest-<t>min/flowtable.csv, dem.h5 /flowtable/).
struct FlowTableRow {
  FlowPhase phase = FlowPhase::rest;  // the phase the unit ran in
  int test = 0;
  double rest_min = 0.0;
  double t_since_lift_s = 0.0;        // DEM time since the lift began
  SpreadMeasurement spread;           // after the unit
  double kinetic_energy_J = 0.0, at_rest_threshold_J = 0.0;
  double cone_lift_m = 0.0, table_z_m = 0.0;
  MacroRecord macro;
};
std::vector<std::string> flowtable_row_columns();
std::vector<double> flowtable_row_values(const FlowTableRow& r);

struct FlowTableOutcome {
  double rest_min = 0.0;
  double spread_diameter_mm = 0.0;            // mean of the two diameters
  std::array<double, 2> diameters_mm{};       // along x, along y
  std::array<double, 2> centre_mm{};          // the middle of the two extents (x, y)
  std::size_t deposit_particles = 0, strays = 0;
  double deposit_height_mm = 0.0;
  double wall_s = 0.0;                        // wall-clock time of this test (its rest, lift, drops, spread)
  bool came_to_rest = false;                  // false: stopped by [spread] max_s
  std::string rest_criterion;                 // "kinetic_energy", "spread_steady" or "" (max_s)
  std::uint64_t dem_steps = 0;                // DEM steps of this test
  double dem_time_s = 0.0;                    // DEM time from the start of the lift to the end
  double kinetic_energy_J = 0.0, at_rest_threshold_J = 0.0;  // at the end
  double lift_height_mm = 0.0;
  int drops = 0;
  // the sample when the cone began to rise (after the rest): the kinetics and the DEM's classes
  double x_h = 0.0, x_d = 0.0, x_f = 0.0;
  long clumped = 0, flocculated = 0, dispersed = 0;
  std::size_t bonds = 0, clumps = 0;
  double k_nt_N_per_m = 0.0, k_st_N_per_m = 0.0;
};
nlohmann::json to_json(const FlowTableOutcome& o);
FlowTableOutcome outcome_from_json(const nlohmann::json& j);

// Where a test is: resumable between any two units.
struct FlowTableProgress {
  FlowPhase phase = FlowPhase::rest;
  double lift_start_dem_s = 0.0;   // DEM time the lift began
  double lift_height_m = 0.0;      // the lift (resolved at the start of the lift)
  std::uint64_t start_step = 0;    // the DEM step at the test's start
  double wall_s = 0.0;             // wall-clock time of the units done
  FlowTableOutcome at_lift;        // the sample's state when the lift began
  FlowTableRow last;               // the last unit's row
  SpreadStillness stillness;       // the spread's still stretch ([spread] steady_s)
};

class FlowTableTest {
 public:
  // `sample` holds a fresh, settled sample; `walls` are its wall sets.
  FlowTableTest(const io::CoupledScene& scene, CoupledSample& sample, const FlowTableWalls& walls,
                int test_index, double rest_min);
  bool finished() const { return p_.phase == FlowPhase::done; }
  FlowTableRow next();  // std::logic_error when finished
  FlowTableOutcome outcome() const;  // of a finished test
  const FlowTableProgress& progress() const { return p_; }
  void restore(const FlowTableProgress& p) { p_ = p; }
  std::uint64_t macro_steps_now() const;

  // The prescribed motions, as DEM time since the lift began (pure functions: a restart
  // continues them): the cone's rise and the table's height, m.
  double cone_lift_at(double t_since_lift_s) const;
  double table_z_at(double t_since_lift_s) const;
  double lift_duration_s() const;
  double drops_end_s() const;  // since the lift began: the lift and the drops are over

 private:
  FlowTableRow rest_unit();
  FlowTableRow macro_unit();
  double next_breakpoint(double t_since_lift_s) const;

  const io::CoupledScene& scene_;
  CoupledSample& sample_;
  FlowTableWalls walls_;
  int test_;
  double rest_min_;
  double fall_s_ = 0.0, rise_s_ = 0.0;  // of one drop
  FlowTableProgress p_;
};

struct FlowTableRunOptions {
  std::optional<std::filesystem::path> dir;           // none: no output files at all
  std::optional<std::filesystem::path> restart_from;  // the interrupted run's output directory
  std::optional<std::vector<double>> rest_min;        // instead of the scene's test times
  std::optional<int> threads;                         // instead of the scene's
  const volatile std::sig_atomic_t* stop_requested = nullptr;
  std::function<void(const std::string&)> log;        // set-up and progress lines (none: quiet)
  // When set, called after every unit: a test can end the process there (a kill) to test the
  // restart; returning false stops the run as a stop request would.
  std::function<bool(const FlowTableRow&)> after_unit;
};

struct FlowTableRunInfo : CoupledRunInfo {
  double collar_height_mm = 0.0, settled_top_mm = 0.0;
};

struct FlowTableRunResult {
  bool finished = false, interrupted = false, faulted = false;
  std::string fault_message;
  std::vector<FlowTableOutcome> tests;
  FlowTableRunInfo info;
  std::filesystem::path summary, checkpoint;  // the checkpoint of the test that was interrupted
};

// The run with its status (the command): bad input (scene, options, a checkpoint of another
// scene) → io::InputError before anything is written.
FlowTableRunResult run_flow_table_run(const io::CoupledScene& scene, const FlowTableRunOptions& options);

// Thrown by run_flow_table when the run was stopped (a stop request, after_unit) or faulted.
class FlowTableStopped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// The in-process API: one outcome per test time, in the order of the test times.
std::vector<FlowTableOutcome> run_flow_table(const io::CoupledScene& scene, const FlowTableRunOptions& options);

// summary.json of a flow-table run (docs/COUPLING.md §8).
nlohmann::json flowtable_summary(const io::CoupledScene& scene, const std::vector<FlowTableOutcome>& tests,
                                 const FlowTableRunInfo& info);
// Table 1 of the paper: the mean flow diameter (mm) of series 1–3 right after mixing and after
// 10 min rest; nullopt for another series or rest time.
std::optional<double> table1_diameter_mm(std::optional<int> series, double rest_min);
// The directory of test time `rest_min` inside a run's output directory: "rest-<t>min".
std::string flowtable_test_dir_name(double rest_min);

}  // namespace thixodem::driver
