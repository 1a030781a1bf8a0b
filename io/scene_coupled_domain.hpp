#pragma once
// The numerical domain of a coupled run (`thixodem run`): limits on the scene's values that
// each key's own range cannot express, checked before the run starts so that nothing can only
// fail at its end, run forever or wrap a step count. Outside it: io::InputError naming the file,
// the line, the key and the limit (exit status 2). docs/COUPLING.md ("Numerical domain").
//
//   - the kinetics: the last test's end, rest_min.back() + (2 n - 1) levels of
//     protocol.level_duration_s, within kinetics::domain::max_time_after_mixing_s (1e7 s);
//   - DEM times: protocol.steady.max_window_s, settle.max_s and coupling.macro_step_s at most
//     max_dem_time_s each; with the time step known (check_coupled_steps), one macro step at
//     most max_steps_per_macro_step DEM steps and the whole run (settling, every level of every
//     test at its longest window) at most max_run_steps DEM steps;
//   - the rotor at most max_rotor_rpm (a 34.9 mm disc's rim then moves 0.18 mm per 0.1 ms step).
#include <cstdint>

#include "io/scene_coupled.hpp"

namespace thixodem::io::coupled_domain {

inline constexpr double max_dem_time_s = 1e4;
inline constexpr double max_steps_per_macro_step = 1e9;
inline constexpr double max_run_steps = 1e12;  // as `thixodem dem --steps`
inline constexpr double max_rotor_rpm = 1e3;

}  // namespace thixodem::io::coupled_domain

namespace thixodem::io {

// The limits that need no time step (InputError outside them).
void check_coupled_domain(const CoupledScene& scene);

// The limits on step counts, once the DEM time step dt_s is known (InputError outside them).
void check_coupled_steps(const CoupledScene& scene, double dt_s);

}  // namespace thixodem::io
