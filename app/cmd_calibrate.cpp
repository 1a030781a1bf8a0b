// `thixodem calibrate CALIBRATION.toml [-o DIR] [--threads N] [-q]`
//
// Adjusts the free values a calibration file declares (io/calibration_scene.hpp; format and
// method: docs/CALIBRATION.md) until the evaluator's observables match the targets. Prints a
// line per evaluated point (values, observables, residuals, objective, runs and cache hits,
// elapsed time and ETA); writes DIR/calibrated.toml (the base scene with the best values, each
// changed line marked), DIR/calibration.json (everything, with timings and ranks) and
// DIR/evaluations.csv (every point), atomically; DIR/evaluations/ is the evaluation cache, so a
// killed calibration run again in the same DIR repeats no finished run.
//
// Under mpirun (`mpirun -n K thixodem calibrate ...`) the runs of each point are spread over the
// K ranks (driver/ensemble.hpp); rank 0 reads, prints and writes; the results do not depend on K.
// Exit status: 0 done; 2 bad input (calibration file, base scene, a bound the scene reader
// refuses, DIR used by another calibration) before any run; 1 a failed run or internal error.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>

#include "app/commands.hpp"
#include "driver/calibration.hpp"
#include "driver/evaluation.hpp"
#include "driver/evaluation_cache.hpp"
#include "io/atomic_file.hpp"
#include "io/calibration_scene.hpp"
#include "io/input_error.hpp"

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string file;
  std::string out_dir;
  int threads = 0;
  bool quiet = false;
};

std::string utc_date() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[16];
  std::strftime(b, sizeof b, "%Y-%m-%d", &tm);
  return b;
}

int run_calibrate(const CalibrateArgs& a) {
  // first: MPI (if launched by mpirun) is initialised before any OpenMP region; the other ranks
  // serve the root's batches and return when it is done
  const std::unique_ptr<driver::EnsemblePool> pool = driver::make_evaluation_pool();
  if (!pool->is_root()) {
    pool->serve();
    return 0;
  }
  const io::CalibrationSpec spec = io::read_calibration(a.file);
  driver::check_calibration(spec, a.threads);  // bad input: exit 2 before DIR is made
  const fs::path dir = a.out_dir.empty() ? fs::path("out") / fs::path(a.file).stem() : fs::path(a.out_dir);
  fs::create_directories(dir);
  std::unique_ptr<io::DirectoryLock> lock;
  try {
    lock = std::make_unique<io::DirectoryLock>(dir, "calibrate.lock");
  } catch (const io::DirectoryBusy& e) {
    throw io::InputError(dir.string(), std::nullopt, "output-dir", e.what());
  }
  const fs::path cache = dir / "evaluations";
  driver::remove_stale_cache_temporaries(cache);
  for (const char* name : {"calibrated.toml", "calibration.json", "evaluations.csv"}) io::remove_stale_temporaries(dir / name);

  driver::CalibrationOptions options;
  options.cache_dir = cache;
  options.threads = a.threads;
  options.note = "calibrated by thixodem calibrate " + utc_date() + " (" + fs::path(a.file).filename().string() + ")";
  if (!a.quiet)
    options.print = [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
  const driver::CalibrationResult result = driver::run_calibration(spec, *pool, options);
  // the calibrated scene is built (and checked) before anything is written
  const std::string scene = driver::calibrated_scene_text(spec, result, options.note);
  io::write_text_atomically(dir / "evaluations.csv", driver::evaluations_csv(spec, result));
  io::write_text_atomically(dir / "calibration.json", driver::calibration_json(spec, result));
  io::write_text_atomically(dir / "calibrated.toml", scene);
  if (!a.quiet) {
    const auto& best = result.points[result.best];
    std::printf("\n%s after %zu points (%zu runs, %zu from the cache, %.1f s, %s)\n", result.stop_reason.c_str(),
                result.points.size(), result.executed + result.from_cache, result.from_cache, result.wall_s,
                result.pool.c_str());
    std::printf("best: evaluation %d, objective %.6g%s\n", best.index, best.objective,
                best.within_tolerance() ? " (every target within its tolerance)" : "");
    for (std::size_t i = 0; i < spec.free.size(); ++i)
      std::printf("  %s = %s\n", spec.free[i].key.c_str(), io::shortest_number_text(best.values[i]).c_str());
    std::printf("wrote %s, %s, %s\n", (dir / "calibrated.toml").c_str(), (dir / "calibration.json").c_str(),
                (dir / "evaluations.csv").c_str());
  }
  return 0;
}

}  // namespace

void add_calibrate_command(CLI::App& root, int& exit_code) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = root.add_subcommand(
      "calibrate", "adjust a scene's free values until its runs match measured targets (docs/CALIBRATION.md); "
                   "under mpirun the runs are spread over the ranks");
  cmd->add_option("calibration", args->file, "calibration file (TOML: base_scene, [[free]], [[target]], ...)")->required();
  cmd->add_option("-o,--output", args->out_dir, "output directory (default: out/<calibration name>); holds the evaluation cache");
  cmd->add_option("--threads", args->threads, "OpenMP threads of each run on each rank (0 = the scene's setting)")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("-q,--quiet", args->quiet, "no progress output");
  cmd->callback([args, &exit_code] { exit_code = run_calibrate(*args); });
}

}  // namespace thixodem::app
