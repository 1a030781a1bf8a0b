#include "io/scene_coupled_domain.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include "io/input_error.hpp"
#include "io/toml_reader.hpp"
#include "kinetics/numerical_domain.hpp"

namespace thixodem::io {
namespace {

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

// An InputError at `table.key` of the scene's text.
InputError at(const CoupledScene& s, std::string_view table, std::string_view key, const std::string& what) {
  const std::string path = table.empty() ? std::string(key) : std::string(table) + "." + std::string(key);
  return InputError(s.source_name, line_of_key(s.text, s.source_name, table, key), path, what);
}

}  // namespace

void check_coupled_domain(const CoupledScene& s) {
  namespace cd = coupled_domain;
  const double t_max = kinetics::domain::max_time_after_mixing_s;
  const double levels = static_cast<double>(2 * s.protocol.up_rpm.size() - 1);
  const double last_rest_s = s.rest_min.empty() ? 0.0 : 60.0 * s.rest_min.back();
  if (levels * s.protocol.level_duration_s > t_max)
    throw at(s, "protocol", "level_duration_s",
             "expected at most " + num(t_max / levels) + " s per level: " + num(levels) + " levels of " +
                 num(s.protocol.level_duration_s) + " s would take the kinetics past " + num(t_max) +
                 " s after mixing, the end of their verified numerical domain");
  if (last_rest_s + levels * s.protocol.level_duration_s > t_max)
    throw at(s, "", "rest_min",
             "expected the last test time at most " + num((t_max - levels * s.protocol.level_duration_s) / 60.0) +
                 " min: its test would end past " + num(t_max) +
                 " s after mixing, the end of the kinetics' verified numerical domain");
  if (s.protocol.steady.max_window_s > cd::max_dem_time_s)
    throw at(s, "protocol.steady", "max_window_s",
             "expected a DEM time per level of at most " + num(cd::max_dem_time_s) + " s, got " +
                 num(s.protocol.steady.max_window_s));
  if (s.settle.max_s > cd::max_dem_time_s)
    throw at(s, "settle", "max_s",
             "expected a settling time of at most " + num(cd::max_dem_time_s) + " s, got " + num(s.settle.max_s));
  if (s.coupling.macro_step_s > cd::max_dem_time_s)
    throw at(s, "coupling", "macro_step_s",
             "expected a macro step of at most " + num(cd::max_dem_time_s) + " s, got " +
                 num(s.coupling.macro_step_s));
  if (s.protocol.dem_min_rpm > cd::max_rotor_rpm)
    throw at(s, "protocol", "dem_min_rpm",
             "expected a rotor speed of at most " + num(cd::max_rotor_rpm) + " rpm, got " +
                 num(s.protocol.dem_min_rpm));
  for (double rpm : s.protocol.up_rpm)
    if (rpm > cd::max_rotor_rpm)
      throw at(s, "protocol", "rpm",
               "expected rotor speeds of at most " + num(cd::max_rotor_rpm) + " rpm, got " + num(rpm));
}

void check_coupled_steps(const CoupledScene& s, double dt) {
  namespace cd = coupled_domain;
  if (!(dt > 0.0) || !std::isfinite(dt)) return;  // the engine refuses such a step itself
  if (s.coupling.macro_step_s / dt > cd::max_steps_per_macro_step)
    throw at(s, "coupling", "macro_step_s",
             "expected at most " + num(cd::max_steps_per_macro_step) + " DEM steps per macro step: " +
                 num(s.coupling.macro_step_s) + " s at dt = " + num(dt) + " s is " +
                 num(s.coupling.macro_step_s / dt) + "; give at most " +
                 num(cd::max_steps_per_macro_step * dt) + " s");
  const double levels = static_cast<double>(2 * s.protocol.up_rpm.size() - 1);
  const double tests = static_cast<double>(std::max<std::size_t>(1, s.rest_min.size()));
  const double window = std::max(s.protocol.steady.max_window_s, s.coupling.macro_step_s);
  const double steps = (s.settle.max_s + tests * levels * window) / dt;
  if (steps > cd::max_run_steps)
    throw at(s, "protocol.steady", "max_window_s",
             "the run could take " + num(steps) + " DEM steps (settling " + num(s.settle.max_s) + " s + " +
                 num(tests * levels) + " levels of up to " + num(window) + " s at dt = " + num(dt) +
                 " s), more than " + num(cd::max_run_steps) +
                 ": shorten max_window_s or [settle] max_s, or stiffen less (dt follows k_n and the lightest particle)");
}

}  // namespace thixodem::io
