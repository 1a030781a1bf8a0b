#pragma once
// The calibration loop of `thixodem calibrate` (docs/CALIBRATION.md): a derivative-free,
// bound-constrained optimiser (NLopt's BOBYQA, or its Nelder–Mead) over the free values of a
// calibration file (io/calibration_scene.hpp), each point evaluated as one BATCH of independent
// runs (every condition x every repeat seed) on the ensemble's ranks (driver/evaluation.hpp).
//
// Objective of a point: the sum over targets of r² with r = (simulated − value) / tolerance,
// where simulated is the observable of the target's condition averaged over the repeats. The
// optimiser works in coordinates scaled to [0, 1] per free value (lower → 0, upper → 1), so one
// initial step and one x tolerance serve values of any magnitude.
//
// Determinism: the sequence of points depends only on the objective values, and those only on
// the runs' observables, which the batch returns in job order whatever the number of ranks:
// the same calibration with 1 and K ranks visits the same points and gives the same numbers
// (tests/calibration). A rerun with the same inputs in the same output directory visits the
// same points again and reads every finished run from the evaluation cache.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "driver/ensemble.hpp"
#include "driver/evaluation.hpp"
#include "io/calibration_scene.hpp"

namespace thixodem::driver {

struct CalibrationOptions {
  std::filesystem::path cache_dir;                // the evaluation cache (empty: none)
  int threads = 0;                                // OpenMP threads per run (0: the scene's setting)
  std::string note = "calibrated";                // the mark on each changed line of the scene
  std::function<void(const std::string&)> print;  // one line per event; empty: silent
};

struct CalibrationPoint {
  int index = 0;                        // 1-based, in the order evaluated
  std::vector<double> p;                // optimiser coordinates (the free values' mode units)
  std::vector<double> values;           // the scene values they give
  std::vector<double> simulated;        // per target: its observable, mean over the repeats
  std::vector<double> residuals;        // per target: (simulated − value) / tolerance
  double objective = 0.0;               // Σ residual²
  std::vector<Observables> runs;        // every run's observables (condition-major, then repeat)
  std::vector<int> ranks;               // the rank of each run (0 for a cached run)
  std::vector<double> run_wall_s;       // the wall time of each run (a cached run: when it ran)
  std::vector<bool> run_cached;         // whether each run came from the cache
  std::size_t executed = 0, from_cache = 0;
  double wall_s = 0.0;                  // of this point's batch
  bool within_tolerance() const;        // every |residual| <= 1
};

struct CalibrationResult {
  std::vector<CalibrationPoint> points;
  std::size_t best = 0;                 // index into points: the least objective (the first on ties)
  std::string stop_reason;
  std::size_t executed = 0, from_cache = 0;
  double wall_s = 0.0;
  std::string pool;                     // EnsemblePool::describe()
  int ranks = 1;
};

// The jobs of point p: every condition x every repeat, in that order.
std::vector<EvaluationJob> calibration_jobs(const io::CalibrationSpec& spec, const std::vector<double>& p, int threads);

// Checks a calibration before anything runs: the evaluator exists and gives every target's
// observable, the base scene reads (its own file:line:key errors), and the scene reads with
// each free value at its lower and upper bound under every condition (else an InputError at
// that [[free]] entry). Throws io::InputError.
void check_calibration(const io::CalibrationSpec& spec, int threads);

// Runs the calibration (root only; the other ranks serve the pool). Calls check_calibration first.
CalibrationResult run_calibration(const io::CalibrationSpec& spec, EnsemblePool& pool, const CalibrationOptions& options);

// The base scene's original text with the best point's values set and marked
// (io::mark_scene_values), under a header comment naming the calibration.
std::string calibrated_scene_text(const io::CalibrationSpec& spec, const CalibrationResult& result,
                                  const std::string& note);

// Every evaluation as CSV: index, the free values, per target the simulated value and residual,
// the objective. No timings or cache counts: the file is the same for any number of ranks and
// for a resumed run.
std::string evaluations_csv(const io::CalibrationSpec& spec, const CalibrationResult& result);
// The whole record as JSON: inputs, the best point, the stop reason, every evaluation with its
// runs (observables, rank, cache) and timings.
std::string calibration_json(const io::CalibrationSpec& spec, const CalibrationResult& result);

}  // namespace thixodem::driver
