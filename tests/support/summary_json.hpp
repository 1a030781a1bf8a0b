#pragma once
// A coupled run's summary.json without what depends on the wall clock (the run's and the
// settling's wall_s): what an interrupted and restarted run must reproduce bit for bit.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/support/cli_process.hpp"

namespace test_support {

inline nlohmann::json summary_numbers(const std::filesystem::path& summary) {
  nlohmann::json j = nlohmann::json::parse(slurp(summary));
  j.erase("wall_s");
  j["settle"].erase("wall_s");
  return j;
}

}  // namespace test_support
