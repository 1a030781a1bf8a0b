#pragma once
// Shared by the reliability tests: scratch directories, scene texts, temporaries in a directory.
#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "tests/support/cli_process.hpp"

namespace reliability_test {

namespace fs = std::filesystem;
using test_support::has;
using test_support::Run;

inline fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("thixodem_test_reliability_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::out_of_range("replaced: '" + from + "' not in text");
  return text.replace(at, from.size(), to);
}

// 1-based line of the `nth` line holding `needle` (0 when absent).
inline long line_of(const std::string& text, const std::string& needle, int nth = 1) {
  std::size_t at = std::string::npos, from = 0;
  for (int k = 0; k < nth; ++k) {
    at = text.find(needle, from);
    if (at == std::string::npos) return 0;
    from = at + 1;
  }
  long line = 1;
  for (std::size_t i = 0; i < at; ++i) line += text[i] == '\n';
  return line;
}

// Files whose name holds ".tmp." anywhere under `dir`.
inline std::size_t temporaries_in(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) ++n;
  return n;
}

inline Run run_cli(const std::string& args, const fs::path& cwd, const std::string& env = "") {
  return test_support::run_program(THIXODEM_EXE, args, cwd, env);
}

// A small DEM scene: spheres in a cup, dt given; steps = 400 with a checkpoint every 100 steps.
inline std::string cup_scene() {
  return R"(name = "cup"
dt_s = 1e-5
steps = 400
snapshot_interval_s = 1e-3
timeseries_interval_s = 1e-4
seed = 3

[output]
checkpoint_interval_s = 1e-3

[particles]
count = 40
r_min_mm = 1.0
r_max_mm = 1.5
density_kg_per_m3 = 2500
region = "box"
min_mm = [-8.0, -8.0, 1.0]
max_mm = [8.0, 8.0, 16.0]

[contact.particle]
k_n_N_per_m = 1000
k_s_N_per_m = 300
C_n = 0.2
friction = 0.3

[contact.wall]
k_n_N_per_m = 1000
k_s_N_per_m = 300
C_n = 0.2
friction = 0.3

[[sphere]]
x_mm = [0.0, 0.0, 20.0]
r_mm = 1.2
density_kg_per_m3 = 2500

[[walls]]
name = "floor"
kind = "plane"
point_mm = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[walls]]
name = "cup"
kind = "cylinder"
side = "inside"
radius_mm = 20.0
z_min_mm = 0.0
z_max_mm = 40.0
)";
}

}  // namespace reliability_test
