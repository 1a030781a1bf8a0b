// The built-in evaluators of driver/evaluation.hpp. Adding one is one add() call here (the
// flow-table evaluator will read a coupled scene and give its spread diameters).
//
// kinetics: the population run of `thixodem kinetics` (io/scenario_kinetics.hpp,
//   kinetics/population_ode.hpp) over the scenario's schedule; the observables are the state at
//   the end of the schedule: x_h, x_d, x_f (fractions N_•/N), the bond stiffnesses of
//   Eqs 16–17 at that x_f (k_nt_N_per_m, k_st_N_per_m) and the schedule's end (t_end_min).
//   Milliseconds per run for the paper's schedules: the cheap, deterministic evaluator of the
//   calibration's tests and examples.
#include <algorithm>

#include "driver/evaluation.hpp"
#include "io/input_error.hpp"
#include "io/scenario_kinetics.hpp"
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

}  // namespace

void add_builtin_evaluators(EvaluatorRegistry& registry) { registry.add(kinetics_evaluator()); }

}  // namespace thixodem::driver
