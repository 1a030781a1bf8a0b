#include "driver/evaluation.hpp"

#include <chrono>
#include <cmath>
#include <optional>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "driver/evaluation_cache.hpp"
#include "io/input_error.hpp"

namespace thixodem::driver {
namespace fs = std::filesystem;

void EvaluatorRegistry::add(Evaluator e) {
  const std::string name = e.name;
  evaluators_[name] = std::move(e);
}

const Evaluator* EvaluatorRegistry::find(const std::string& name) const {
  const auto it = evaluators_.find(name);
  return it == evaluators_.end() ? nullptr : &it->second;
}

std::vector<std::string> EvaluatorRegistry::names() const {
  std::vector<std::string> n;
  for (const auto& [k, v] : evaluators_) n.push_back(k);
  return n;
}

EvaluatorRegistry& evaluator_registry() {
  static EvaluatorRegistry registry = [] {
    EvaluatorRegistry r;
    add_builtin_evaluators(r);
    return r;
  }();
  return registry;
}

namespace {

const Evaluator& evaluator_named(const std::string& name) {
  const Evaluator* e = evaluator_registry().find(name);
  if (!e) {
    std::string known;
    for (const auto& n : evaluator_registry().names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("no evaluator named \"" + name + "\" (known: " + known + ")");
  }
  return *e;
}

}  // namespace

std::string run_evaluation_job(const std::string& job_json) {
  nlohmann::json result;
  try {
    const nlohmann::json j = nlohmann::json::parse(job_json);
    EvaluationJob job;
    job.evaluator = j.at("evaluator").get<std::string>();
    job.input.scene_text = j.at("scene_text").get<std::string>();
    job.input.source_name = j.at("source_name").get<std::string>();
    job.input.threads = j.at("threads").get<int>();
    const Evaluator& e = evaluator_named(job.evaluator);
    const auto t0 = std::chrono::steady_clock::now();
    EvaluationRecord r;
    r.observables = e.run(job.input);
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string cache_file = j.at("cache_file").get<std::string>();
    if (!cache_file.empty()) store_evaluation(cache_file, j.at("key").get<std::string>(), r);
    nlohmann::json obs = nlohmann::json::object();
    for (const auto& [name, v] : r.observables) obs[name] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
    result["ok"] = true;
    result["observables"] = obs;
    result["wall_s"] = r.wall_s;
  } catch (const io::InputError& ex) {
    // the scene's fault: the caller reports it at its file, line and key (exit 2)
    result = nlohmann::json{{"ok", false}, {"error", ex.what()}, {"input_error", true},
                            {"file", ex.file()}, {"key", ex.key()}, {"problem", ex.problem()},
                            {"line", ex.line() ? nlohmann::json(*ex.line()) : nlohmann::json()}};
  } catch (const std::exception& ex) {
    result = nlohmann::json{{"ok", false}, {"error", ex.what()}, {"input_error", false}};
  }
  return result.dump();
}

EvaluationBatch run_evaluations(EnsemblePool& pool, const std::vector<EvaluationJob>& jobs, const fs::path& cache_dir) {
  EvaluationBatch batch;
  batch.records.resize(jobs.size());
  std::vector<std::size_t> pending;
  std::vector<std::string> texts;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const EvaluationJob& job = jobs[i];
    const Evaluator& e = evaluator_named(job.evaluator);
    if (e.check) e.check(job.input);
    const std::string key = evaluation_cache_key(job);
    fs::path file;
    if (!cache_dir.empty()) {
      file = evaluation_cache_file(cache_dir, key);
      if (auto r = read_cached_evaluation(file, key)) {
        batch.records[i] = *r;
        ++batch.from_cache;
        continue;
      }
    }
    pending.push_back(i);
    texts.push_back(nlohmann::json{{"evaluator", job.evaluator},
                                   {"scene_text", job.input.scene_text},
                                   {"source_name", job.input.source_name},
                                   {"threads", job.input.threads},
                                   {"cache_file", file.string()},
                                   {"key", key}}
                        .dump());
  }
  if (!cache_dir.empty() && !pending.empty()) fs::create_directories(cache_dir);
  const std::vector<std::string> results = pending.empty() ? std::vector<std::string>{} : pool.run(texts);
  std::string failures;
  std::optional<nlohmann::json> input_error;  // the first run refused for its input, if every failure was
  bool other_failure = false;
  for (std::size_t k = 0; k < pending.size(); ++k) {
    const nlohmann::json r = nlohmann::json::parse(results.at(k));
    EvaluationRecord& rec = batch.records[pending[k]];
    rec.rank = pool.rank_of_job(k);
    if (!r.at("ok").get<bool>()) {
      if (r.value("input_error", false)) {
        if (!input_error) input_error = r;
      } else {
        other_failure = true;
      }
      failures += "\n  run " + std::to_string(pending[k] + 1) + " of the batch (" + jobs[pending[k]].input.source_name +
                  ", rank " + std::to_string(rec.rank) + "): " + r.at("error").get<std::string>();
      continue;
    }
    for (const auto& [name, v] : r.at("observables").items())
      rec.observables[name] = v.is_null() ? std::nan("") : v.get<double>();
    rec.wall_s = r.at("wall_s").get<double>();
    ++batch.executed;
  }
  if (input_error && !other_failure) {
    const nlohmann::json& r = *input_error;
    throw io::InputError(r.at("file").get<std::string>(),
                         r.at("line").is_null() ? std::nullopt : std::optional<long>(r.at("line").get<long>()),
                         r.at("key").get<std::string>(), r.at("problem").get<std::string>());
  }
  if (!failures.empty()) throw std::runtime_error("evaluations failed:" + failures);
  return batch;
}

std::unique_ptr<EnsemblePool> make_evaluation_pool() { return make_ensemble_pool(run_evaluation_job); }

}  // namespace thixodem::driver
