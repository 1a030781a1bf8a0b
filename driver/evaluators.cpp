// The built-in evaluators of driver/evaluation.hpp. Adding one is one add() call here.
//
// kinetics: the population run of `thixodem kinetics` (io/scenario_kinetics.hpp,
//   kinetics/population_ode.hpp) over the scenario's schedule; the observables are the state at
//   the end of the schedule: x_h, x_d, x_f (fractions N_•/N), the bond stiffnesses of
//   Eqs 16–17 at that x_f (k_nt_N_per_m, k_st_N_per_m) and the schedule's end (t_end_min).
//   Milliseconds per run for the paper's schedules: the cheap, deterministic evaluator of the
//   calibration's tests and examples.
// dem: the DEM scene of `thixodem dem` (io/scene_dem.hpp) run for its duration, without
//   outputs; the observables are the world's energies at the end (kinetic_J: translational +
//   rotational, gravitational_J, elastic_J) and its end time (t_end_s). Seconds per run for
//   the bundled scenes: a real DEM load for ensembles (bench/ensemble).
// flow_table: the flow-table test of `thixodem run` (driver/flowtable_run.hpp) at the scene's
//   one test time, without outputs; the observables are the spread (spread_diameter_mm, the
//   two diameters diameter_x_mm and diameter_y_mm) and whether the deposit came to rest
//   (came_to_rest: 1 or 0). Seconds per run for the small scenes, minutes for the paper's.
#include <algorithm>
#include <optional>

#include "driver/evaluation.hpp"
#include "driver/flowtable_run.hpp"
#include "io/input_error.hpp"
#include "io/scenario_kinetics.hpp"
#include "io/scene_coupled.hpp"
#include "io/scene_dem.hpp"
#include "kinetics/bond_stiffness.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::driver {
namespace {

io::KineticsScenario read_checked(const EvaluationInput& in) {
  io::KineticsScenario sc = io::parse_kinetics_scenario(in.scene_text, in.source_name);
  const auto problems = kinetics::parameter_problems(sc.parameters);
  if (!problems.empty()) throw io::InputError(in.source_name, std::nullopt, "mortar", problems.front());
  return sc;
}

Evaluator kinetics_evaluator() {
  Evaluator e;
  e.name = "kinetics";
  e.description = "the population ODE of `thixodem kinetics` over the scenario's schedule; the state at its end";
  e.observables = {"x_h", "x_d", "x_f", "k_nt_N_per_m", "k_st_N_per_m", "t_end_min"};
  e.check = [](const EvaluationInput& in) { read_checked(in); };
  e.run = [](const EvaluationInput& in) {
    const io::KineticsScenario sc = read_checked(in);
    kinetics::PopulationIntegrator integrator(kinetics::derive_rates(sc.parameters), io::population_options(sc.ode));
    const kinetics::PopulationState s = integrator.run(sc.schedule).final_state();
    const auto k = kinetics::bond_stiffness_eq16_17(sc.parameters, std::clamp(s.x_f, 0.0, 1.0));
    return Observables{{"x_h", s.x_h},
                       {"x_d", s.x_d},
                       {"x_f", s.x_f},
                       {"k_nt_N_per_m", k.k_nt_N_per_m},
                       {"k_st_N_per_m", k.k_st_N_per_m},
                       {"t_end_min", s.t_s / 60.0}};
  };
  return e;
}

Evaluator dem_evaluator() {
  Evaluator e;
  e.name = "dem";
  e.description = "the DEM scene of `thixodem dem` run for its duration; the energies at its end";
  e.observables = {"kinetic_J", "gravitational_J", "elastic_J", "t_end_s"};
  e.check = [](const EvaluationInput& in) { io::parse_dem_scene(in.scene_text, in.source_name); };
  e.run = [](const EvaluationInput& in) {
    const io::DemScene scene = io::parse_dem_scene(in.scene_text, in.source_name);
    const auto world = io::build_dem_world(scene, in.threads > 0 ? std::optional<int>(in.threads) : std::nullopt);
    world->advance(io::steps_for(scene, world->dt_s()));
    const dem::EnergyReport en = world->energies();
    return Observables{{"kinetic_J", en.kinetic_translational + en.kinetic_rotational},
                       {"gravitational_J", en.gravitational},
                       {"elastic_J", en.elastic},
                       {"t_end_s", world->time_s()}};
  };
  return e;
}

// A flow-table scene; one test time per run (checked when it runs: a calibration's base scene may
// list several, its conditions say which, e.g. `set = { rest_min = [10] }`), so every run is one
// job for the pool and one entry of the cache.
io::CoupledScene read_flow_table_scene(const EvaluationInput& in, bool one_test_time) {
  io::CoupledScene scene = io::parse_coupled_scene(in.scene_text, in.source_name);
  if (scene.test != io::CoupledTest::flow_table)
    throw io::InputError(in.source_name, std::nullopt, "test",
                         std::string("the flow_table evaluator runs flow-table scenes (test = \"flow-table\"), got \"") +
                             io::to_string(scene.test) + "\"");
  if (one_test_time && scene.rest_min.size() != 1)
    throw io::InputError(in.source_name, std::nullopt, "rest_min",
                         "the flow_table evaluator runs one test time per run, got " +
                             std::to_string(scene.rest_min.size()) +
                             ": give each rest time its own [[condition]] (set = { rest_min = [t] })");
  return scene;
}

Evaluator flow_table_evaluator() {
  Evaluator e;
  e.name = "flow_table";
  e.description = "the flow-table test of `thixodem run` at the scene's one test time; the spread";
  e.observables = {"spread_diameter_mm", "diameter_x_mm", "diameter_y_mm", "came_to_rest"};
  e.check = [](const EvaluationInput& in) { read_flow_table_scene(in, false); };
  e.run = [](const EvaluationInput& in) {
    const io::CoupledScene scene = read_flow_table_scene(in, true);
    FlowTableRunOptions o;
    if (in.threads > 0) o.threads = in.threads;
    const std::vector<FlowTableOutcome> out = run_flow_table(scene, o);
    const FlowTableOutcome& r = out.at(0);
    return Observables{{"spread_diameter_mm", r.spread_diameter_mm},
                       {"diameter_x_mm", r.diameters_mm[0]},
                       {"diameter_y_mm", r.diameters_mm[1]},
                       {"came_to_rest", r.came_to_rest ? 1.0 : 0.0}};
  };
  return e;
}

}  // namespace

void add_builtin_evaluators(EvaluatorRegistry& registry) {
  registry.add(kinetics_evaluator());
  registry.add(dem_evaluator());
  registry.add(flow_table_evaluator());
}

}  // namespace thixodem::driver
