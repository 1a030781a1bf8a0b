#pragma once
// Shared helpers of the dem_io tests: a small valid scene as text (two spheres in a beaker),
// line lookup in a text, scratch directories.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace dem_io_test {

namespace fs = std::filesystem;

// Two spheres of r = 2 mm resting 8 mm above the floor of a 30 mm beaker; soft contacts so that
// dt_crit ~ 3e-4 s, far above dt = 1e-5 s.
inline std::string tiny_scene() {
  return R"(name = "tiny"
dt_s = 1e-5
steps = 10
seed = 3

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
x_mm = [0.0, 0.0, 10.0]
r_mm = 2.0
density_kg_per_m3 = 2500

[[sphere]]
x_mm = [10.0, 0.0, 10.0]
r_mm = 2.0
density_kg_per_m3 = 2500

[[walls]]
name = "floor"
kind = "plane"
point_mm = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[walls]]
name = "beaker"
kind = "cylinder"
side = "inside"
radius_mm = 30.0
z_min_mm = 0.0
z_max_mm = 50.0
)";
}

// `text` with the first occurrence of `from` replaced by `to` (the test fails loudly through
// an out-of-range exception when `from` is absent).
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::out_of_range("replaced: '" + from + "' not in text");
  return text.replace(at, from.size(), to);
}

// 1-based line of the first line containing `needle`, counted from the `nth` (1-based)
// occurrence of it; 0 when absent.
inline long line_of(const std::string& text, const std::string& needle, int nth = 1) {
  std::size_t at = std::string::npos, from = 0;
  for (int k = 0; k < nth; ++k) {
    at = text.find(needle, from);
    if (at == std::string::npos) return 0;
    from = at + 1;
  }
  long line = 1;
  for (std::size_t i = 0; i < at; ++i)
    if (text[i] == '\n') ++line;
  return line;
}

inline fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("thixodem_test_dem_io_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace dem_io_test
