#pragma once
// Evaluations: one run of a scene that gives named numbers (observables), run as the jobs of an
// ensemble (driver/ensemble.hpp) and cached on disk (driver/evaluation_cache.hpp). This is the
// interface a calibration (driver/calibration.hpp) and any other batch of independent runs use:
// an evaluator turns a scene's TEXT into observables, and run_evaluations() runs a batch of
// them over the pool's ranks.
//
// Registering an evaluator (driver/evaluators.cpp holds the built-in ones):
//
//   Evaluator e;
//   e.name = "flow_table";
//   e.description = "spread diameters of the flow-table test (driver/flowtable_run.hpp)";
//   e.observables = {"spread_diameter_mm"};
//   e.check = [](const EvaluationInput& in) { io::parse_coupled_scene(in.scene_text, in.source_name); };
//   e.run = [](const EvaluationInput& in) { ... return Observables{{"spread_diameter_mm", d}}; };
//   evaluator_registry().add(std::move(e));
#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "driver/ensemble.hpp"

namespace thixodem::driver {

using Observables = std::map<std::string, double>;

struct EvaluationInput {
  std::string scene_text;   // the full scene, as the evaluator's reader takes it
  std::string source_name;  // how messages name it
  int threads = 0;          // OpenMP threads of this run; 0: the scene's own setting
};

struct Evaluator {
  std::string name;
  std::string description;
  std::vector<std::string> observables;  // every name run() gives (checked against targets up front)
  // Reads the scene as run() will, without running: io::InputError for bad input. Cheap.
  std::function<void(const EvaluationInput&)> check;
  // The run. Deterministic for a given input (the cache and the K-independence rely on it).
  std::function<Observables(const EvaluationInput&)> run;
};

class EvaluatorRegistry {
 public:
  void add(Evaluator e);  // replaces one of the same name
  const Evaluator* find(const std::string& name) const;
  std::vector<std::string> names() const;

 private:
  std::map<std::string, Evaluator> evaluators_;
};

// The process-wide registry, holding the built-in evaluators (driver/evaluators.cpp).
EvaluatorRegistry& evaluator_registry();
// The built-in evaluators (added to evaluator_registry() on its first use).
void add_builtin_evaluators(EvaluatorRegistry& registry);

struct EvaluationJob {
  std::string evaluator;
  EvaluationInput input;
};

struct EvaluationRecord {
  Observables observables;
  double wall_s = 0.0;      // of the run that produced it (a cached record keeps its own)
  bool from_cache = false;
  int rank = 0;             // the rank that ran it (0 for a cached record)
};

struct EvaluationBatch {
  std::vector<EvaluationRecord> records;  // in job order
  std::size_t executed = 0;               // runs made now
  std::size_t from_cache = 0;             // records read from the cache
};

// Runs `jobs` over `pool` (root only): each job whose cache file (in `cache_dir`; empty: no
// cache) holds its key is read, the others run on the ranks and store their result there
// themselves as soon as they finish. Every job's input is checked by its evaluator on the root
// first (io::InputError before anything runs). A run that throws makes run_evaluations throw
// (io::InputError stays one) after the batch, naming the job.
EvaluationBatch run_evaluations(EnsemblePool& pool, const std::vector<EvaluationJob>& jobs,
                                const std::filesystem::path& cache_dir);

// The job function of the pool (every rank): a JSON job of run_evaluations in, a JSON result out.
std::string run_evaluation_job(const std::string& job_json);

// The pool of this process with run_evaluation_job as its job function.
std::unique_ptr<EnsemblePool> make_evaluation_pool();

}  // namespace thixodem::driver
