#include "driver/evaluation_cache.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/atomic_file.hpp"
#include "io/content_hash.hpp"
#include "thixodem_version.hpp"

namespace thixodem::driver {
namespace fs = std::filesystem;
namespace {
constexpr int cache_format = 1;
}

std::string evaluation_cache_key(const EvaluationJob& job) {
  std::string k = "thixodem evaluation, cache format " + std::to_string(cache_format) + "\n";
  k += std::string("build ") + version + " " + git_hash + "\n";
  k += "evaluator " + job.evaluator + "\n";
  k += "threads " + std::to_string(job.input.threads) + "\n";
  k += "scene\n" + job.input.scene_text;
  return k;
}

fs::path evaluation_cache_file(const fs::path& cache_dir, const std::string& key) {
  return cache_dir / ("eval-" + io::content_hash_hex(key) + ".json");
}

std::optional<EvaluationRecord> read_cached_evaluation(const fs::path& file, const std::string& key) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.at("key").get<std::string>() != key) return std::nullopt;
    EvaluationRecord r;
    for (const auto& [name, v] : j.at("observables").items())
      r.observables[name] = v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
    r.wall_s = j.at("wall_s").get<double>();
    r.from_cache = true;
    return r;
  } catch (const std::exception&) {
    return std::nullopt;  // damaged or of another format: a miss
  }
}

void store_evaluation(const fs::path& file, const std::string& key, const EvaluationRecord& record) {
  nlohmann::json j;
  j["key"] = key;
  nlohmann::json obs = nlohmann::json::object();
  for (const auto& [name, v] : record.observables) obs[name] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  j["observables"] = obs;
  j["wall_s"] = record.wall_s;
  io::write_text_atomically(file, j.dump(1) + "\n");
}

std::size_t remove_stale_cache_temporaries(const fs::path& cache_dir) {
  std::error_code ec;
  if (!fs::is_directory(cache_dir, ec)) return 0;
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(cache_dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(".eval-", 0) == 0 && name.find(".json.tmp.") != std::string::npos) stale.push_back(e.path());
  }
  std::size_t n = 0;
  for (const auto& p : stale)
    if (fs::remove(p, ec)) ++n;
  return n;
}

}  // namespace thixodem::driver
