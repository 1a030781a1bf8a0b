#pragma once
// The coupled run of `thixodem run` (docs/COUPLING.md, docs/CLI.md): the viscometer test's work
// units (driver/viscometer_run.hpp) driven through a DEM run session (driver/dem_run_session.hpp)
// so that the outputs, the checkpoints and the stops are those of `thixodem dem`:
//
//   DIR/dem.h5 + dem_parts/ + dem.xdmf   snapshots (after every rest and every
//                                        snapshot_every_levels levels; particles coloured by
//                                        class, bonds as lines, clumps) and the DEM time series
//                                        (one row per macro step: energies, wall loads)
//   DIR/coupled.csv, dem.h5 /coupled/    one row per work unit (viscometer_row_columns)
//   DIR/checkpoint.h5                    the state to continue: world, bonds, clumps, and the
//                                        section "coupled" (kinetic state, the run's progress
//                                        and results so far, the last local shear rates)
//   DIR/summary.json, DIR/loops.png      at the end
//
// Checkpoints: every `checkpoint_interval_s` of wall-clock time between two units, when the stop
// flag is raised (SIGINT/SIGTERM: then the run returns interrupted), and at the end. A restart
// (`restart_from`: the run's output directory) rebuilds the world from the scene, restores
// everything and continues at the next unit: with one thread or the cost balance, its outputs
// and summary are those of the uninterrupted run, bit for bit.
#include <csignal>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "driver/viscometer_report.hpp"
#include "driver/viscometer_run.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

struct CoupledRunOptions {
  std::filesystem::path dir;
  std::optional<std::filesystem::path> restart_from;  // the interrupted run's output directory
  const volatile std::sig_atomic_t* stop_requested = nullptr;
  std::function<void(const std::string&)> log;           // set-up and per-level lines
  // When set, called after every unit: a test can end the process there (a kill) to test the
  // restart; returning false stops the run as a stop request would.
  std::function<bool(const ViscometerRow&)> after_unit;
};

struct CoupledRunResult {
  bool finished = false;
  bool interrupted = false;
  bool faulted = false;
  std::string fault_message;
  std::vector<TestResult> tests;
  ViscometerRunInfo info;
  std::filesystem::path summary, checkpoint;
};

// Bad input (scene, a checkpoint of another scene) → io::InputError before anything is written.
CoupledRunResult run_viscometer(const io::CoupledScene& scene, const CoupledRunOptions& options);

}  // namespace thixodem::driver
