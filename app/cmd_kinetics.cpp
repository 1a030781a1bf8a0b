// `thixodem kinetics [SCENARIO.toml] [-o DIR]`  and  `thixodem kinetics point ...`
//
// kinetics: reads a scenario (docs/SCENARIO.md; the bundled scenes/default.toml when none is
//   given), integrates the population ODE (CVODE BDF, analytic Jacobian) over its schedule,
//   prints a table (time, x_h, x_d, x_f, k_nt, k_st, discrete counts) and writes
//   DIR/kinetics.csv and DIR/kinetics.h5 (io/kinetics_output.hpp).
// kinetics point: one state point — rest state at t0, Eq 12 exact/printed, Eq 10, the ODE
//   with and without reflocculation after t* of shear, and Eqs 16–17; --json prints one
//   object whose keys are documented in docs/CLI.md and kept stable.
// Bad input (file, option value) → io::InputError → exit status 2, before anything is written.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/input_error.hpp"
#include "io/kinetics_output.hpp"
#include "io/scenario_kinetics.hpp"
#include "kinetics/activation.hpp"
#include "kinetics/bond_stiffness.hpp"
#include "kinetics/discrete_classes.hpp"
#include "kinetics/numerical_domain.hpp"
#include "kinetics/paper_series.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"
#include "kinetics/state_point.hpp"
#include "thixodem_version.hpp"

#ifndef THIXODEM_SOURCE_DIR
#define THIXODEM_SOURCE_DIR ""
#endif

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;
namespace kin = thixodem::kinetics;

// "%.<digits><conv>" of x, e.g. fmt_num(x, 0, 'f'), fmt_num(x, 4, 'g').
std::string fmt_num(double x, int digits, char conv) {
  char buf[64];
  switch (conv) {
    case 'f': std::snprintf(buf, sizeof buf, "%.*f", digits, x); break;
    case 'e': std::snprintf(buf, sizeof buf, "%.*e", digits, x); break;
    default: std::snprintf(buf, sizeof buf, "%.*g", digits, x); break;
  }
  return buf;
}

// The bundled default scene: next to the sources (build tree), or installed beside the
// executable (../share/thixodem/scenes, or scenes/ next to it).
fs::path find_default_scene() {
  std::vector<fs::path> candidates;
  const std::string src = THIXODEM_SOURCE_DIR;
  if (!src.empty()) candidates.push_back(fs::path(src) / "scenes" / "default.toml");
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / ".." / "share" / "thixodem" / "scenes" / "default.toml");
    candidates.push_back(exe.parent_path() / "scenes" / "default.toml");
  }
  for (const auto& c : candidates)
    if (fs::is_regular_file(c, ec)) return c;
  std::string tried;
  for (const auto& c : candidates) tried += "\n  " + c.string();
  throw io::InputError("scenes/default.toml", std::nullopt, "",
                       "the bundled default scene was not found; looked in:" + tried +
                           "\n(give a scenario file: thixodem kinetics SCENARIO.toml)");
}

// Library-side validation (kinetics::parameter_problems) as a second line of defence: the
// scenario reader already checks every key with its line, so this only fires for values that
// are valid one by one but not together.
void check_parameters(const kin::KineticParameters& p, const std::string& file) {
  const auto problems = kin::parameter_problems(p);
  if (problems.empty()) return;
  const std::string& first = problems.front();
  const auto colon = first.find(':');
  const std::string key = colon == std::string::npos ? "" : first.substr(0, colon);
  const std::string what = colon == std::string::npos ? first : first.substr(colon + 2);
  throw io::InputError(file, std::nullopt, key.empty() ? "" : "mortar." + key, what);
}

std::string activation_line(const kin::ActivationReport& a) {
  std::string s = "E = " + fmt_num(a.E_used_J_per_mol, 0, 'f') + " J/mol";
  s += a.source == kin::ActivationSource::given ? " (given)" : " (Eq 2 as printed)";
  if (a.E_eq2_printed_J_per_mol && a.source == kin::ActivationSource::given) {
    s += "; Eq 2 printed: " + fmt_num(*a.E_eq2_printed_J_per_mol, 0, 'f') + " J/mol";
    if (a.eq2_relative_deviation)
      s += std::string(" (") + (*a.eq2_relative_deviation >= 0 ? "+" : "") +
           fmt_num(100.0 * *a.eq2_relative_deviation, 2, 'f') + " %)";
  }
  if (a.E_eq2_sf_J_per_mol) s += ", Schindler-Folliard: " + fmt_num(*a.E_eq2_sf_J_per_mol, 0, 'f') + " J/mol";
  return s;
}

// ---- thixodem kinetics [SCENARIO] -------------------------------------------------------------

struct RunArgs {
  std::string scenario;
  std::string out_dir;
  bool out_dir_given = false;  // -o was on the command line (an empty value is an error)
  bool quiet = false;
};

int run_scenario(const RunArgs& args) {
  if (args.out_dir_given && args.out_dir.empty())
    throw io::InputError("command line", std::nullopt, "--output-dir",
                         "expected a directory name, got an empty string; leave -o out to write "
                         "to out/<scenario name>");
  const fs::path file = args.scenario.empty() ? find_default_scene() : fs::path(args.scenario);
  const io::KineticsScenario sc = io::read_kinetics_scenario(file);
  check_parameters(sc.parameters, sc.source_name);

  const kin::Rates rates = kin::derive_rates(sc.parameters);
  const kin::ActivationReport act = kin::activation_report(sc.parameters);
  const std::vector<double> times = io::kinetics_output_times(sc);

  const std::string units = sc.parameters.units == kin::UnitReading::si ? "si" : "paper-table";
  const std::string stem = file.stem().string().empty() ? std::string("kinetics") : file.stem().string();
  const fs::path dir = args.out_dir.empty() ? fs::path("out") / stem : fs::path(args.out_dir);
  io::KineticsRunInfo info;
  info.scenario_source = sc.source_name;
  info.scenario_text = sc.text;
  info.units = units;
  info.mortar_name = sc.parameters.name;
  info.series = sc.series.value_or(0);
  info.N_star = sc.output.N_star;
  info.reflocculate = sc.ode.reflocculate;
  info.hydration_draw = sc.ode.hydration_draw;
  info.rtol = sc.ode.rtol;
  info.atol = sc.ode.atol;
  info.E_used_J_per_mol = act.E_used_J_per_mol;
  info.assumptions = sc.assumptions;
  // DIR claimed for this run (a second run writing it is refused); the temporaries a killed run
  // left there are removed (only a dead run's: the lock proves that no live one writes DIR)
  std::optional<io::DirectoryLock> lock;
  try {
    lock.emplace(dir, ".kinetics.lock");
  } catch (const io::DirectoryBusy& e) {
    throw io::InputError(dir.string(), std::nullopt, "output-dir", e.what());
  }
  io::remove_stale_temporaries(dir / "kinetics.csv");
  io::remove_stale_temporaries(dir / "kinetics.h5");
  // what could only fail when the results are written, tried before the integration
  io::trial_kinetics_outputs(dir, sc.schedule, info);

  kin::PopulationIntegrator integrator(rates, io::population_options(sc.ode));
  const kin::PopulationResult result = integrator.run(sc.schedule, times);

  io::KineticsSeries series;
  for (const auto& smp : result.samples) {
    const auto& st = smp.state;
    const auto k = kin::bond_stiffness_eq16_17(sc.parameters, std::clamp(st.x_f, 0.0, 1.0));
    const auto n = kin::discrete_counts_eq15(static_cast<long>(sc.output.N_star), st.x_h, st.x_f,
                                             st.x_d);
    series.t_s.push_back(st.t_s);
    series.x_h.push_back(st.x_h);
    series.x_d.push_back(st.x_d);
    series.x_f.push_back(st.x_f);
    series.k_nt_N_per_m.push_back(k.k_nt_N_per_m);
    series.k_st_N_per_m.push_back(k.k_st_N_per_m);
    series.shear_rate_per_s.push_back(smp.shear_rate_per_s);
    series.n_clumped.push_back(static_cast<int>(n.clumped));
    series.n_flocculated.push_back(static_cast<int>(n.flocculated));
    series.n_dispersed.push_back(static_cast<int>(n.dispersed));
    series.segment.push_back(smp.segment + 1);
  }

  const auto paths = io::write_kinetics_outputs(dir, series, sc.schedule, info);

  if (args.quiet) return 0;
  std::printf("thixodem kinetics: %s  [%s]\n", sc.parameters.name.c_str(), sc.source_name.c_str());
  std::printf("units %s | %s | beta = %.4e 1/s | tau_B = %.4g s | T = %g C\n", units.c_str(),
              activation_line(act).c_str(), rates.beta_per_s, rates.tau_B_s(), sc.parameters.T_C);
  std::printf("population ODE: CVODE BDF, analytic Jacobian, rtol %g, atol %g, reflocculate %s, "
              "hydration draw %s; N* = %lld (Eq 15)\n",
              sc.ode.rtol, sc.ode.atol, sc.ode.reflocculate ? "yes" : "no",
              sc.ode.hydration_draw.c_str(), static_cast<long long>(sc.output.N_star));
  for (const auto& a : sc.assumptions) std::printf("assumed: %s\n", a.c_str());
  std::printf("\n%9s %9s %3s  %-22s %10s %10s %11s %10s %11s %11s  %s\n", "t [min]", "t [s]", "seg",
              "segment", "shear[1/s]", "x_h", "x_d", "x_f", "k_nt [N/m]", "k_st [N/m]",
              "N*: clumped/floc/disp");
  for (std::size_t i = 0; i < series.rows(); ++i) {
    const int seg = series.segment[i];
    const std::string label =
        seg == 0 ? std::string("start") : sc.schedule.segments[static_cast<std::size_t>(seg - 1)].label;
    std::printf("%9.3f %9.1f %3d  %-22.22s %10.4g %10.6f %11.4e %10.6f %11.2f %11.2f  %d/%d/%d\n",
                series.t_s[i] / 60.0, series.t_s[i], seg, label.c_str(), series.shear_rate_per_s[i],
                series.x_h[i], series.x_d[i], series.x_f[i], series.k_nt_N_per_m[i],
                series.k_st_N_per_m[i], series.n_clumped[i], series.n_flocculated[i],
                series.n_dispersed[i]);
  }
  const auto& st = result.stats;
  std::printf("\nCVODE: %ld steps, %ld RHS evals, %ld Jacobian evals, %ld segment re-inits, "
              "%ld negative clamps",
              st.steps, st.rhs_evals, st.jac_evals, st.reinits, st.negative_clamps);
  if (st.negative_clamps > 0) std::printf(" (largest %.3g)", st.max_negative_clamped);
  std::printf(", largest sum correction %.3g", st.max_sum_correction);
  if (st.solver_warnings > 0) std::printf(", %ld CVODE warnings", st.solver_warnings);
  std::printf("\nwrote %s\n      %s\n", paths[0].string().c_str(), paths[1].string().c_str());
  return 0;
}

// ---- thixodem kinetics point ------------------------------------------------------------------

struct PointArgs {
  int series = 1;
  double t0_min = 0.0;
  double tstar_s = 0.0;
  double shear_rate_per_s = 0.0;
  std::optional<double> T_C;
  std::string units = "si";
  bool json = false;
};

void require(bool ok, const std::string& option, const std::string& expected, double got) {
  if (!ok) throw io::InputError("command line", std::nullopt, option, "expected " + expected +
                                                                          ", got " + fmt_num(got, 6, 'g'));
}

int run_point(const PointArgs& a) {
  namespace dom = kin::domain;
  const double t_max = dom::max_time_after_mixing_s;
  require(a.series >= 1 && a.series <= 3, "--series", "1, 2 or 3", a.series);
  require(std::isfinite(a.t0_min) && a.t0_min >= 0.0 && 60.0 * a.t0_min <= t_max, "--t0-min",
          "a rest time in [0, " + fmt_num(t_max / 60.0, 6, 'g') +
              "] min (the verified numerical domain: " + fmt_num(t_max, 6, 'g') +
              " s after mixing)",
          a.t0_min);
  require(std::isfinite(a.tstar_s) && a.tstar_s >= 0.0 && 60.0 * a.t0_min + a.tstar_s <= t_max,
          "--tstar-s",
          "a shearing time >= 0 s that ends within " + fmt_num(t_max, 6, 'g') +
              " s after mixing (t0 + t*; the verified numerical domain)",
          a.tstar_s);
  require(std::isfinite(a.shear_rate_per_s) && a.shear_rate_per_s >= 0.0 &&
              a.shear_rate_per_s <= dom::max_shear_rate_per_s,
          "--shear-rate",
          "a shear rate in [0, " + fmt_num(dom::max_shear_rate_per_s, 6, 'g') +
              "] 1/s (the verified numerical domain)",
          a.shear_rate_per_s);
  kin::KineticParameters p = kin::paper_series(a.series);
  if (a.T_C) {
    require(std::isfinite(*a.T_C) && *a.T_C > 0.0 && *a.T_C < 100.0, "--T-C",
            "a temperature above freezing and below boiling (0 < T < 100 C)", *a.T_C);
    p.T_C = *a.T_C;
  }
  p.units = a.units == "paper-table" ? kin::UnitReading::paper_table : kin::UnitReading::si;
  check_parameters(p, "command line");

  const kin::StatePoint sp = kin::state_point(p, 60.0 * a.t0_min, a.tstar_s, a.shear_rate_per_s);
  // No non-finite number in an answer that exits 0 (the library refuses to produce one).
  for (const double v : {sp.rest.x_h, sp.rest.x_d, sp.rest.x_f, sp.eq12_exact.x_fa,
                         sp.eq12_printed.x_fa, sp.eq10.x_fa, sp.ode_refloc.x_f, sp.ode_refloc.x_d,
                         sp.ode_refloc.x_h, sp.ode_norefloc.x_f, sp.ode_norefloc.x_d,
                         sp.ode_norefloc.x_h, sp.k.k_nt_N_per_m, sp.k.k_st_N_per_m})
    if (!std::isfinite(v))
      throw std::runtime_error("kinetics point: a result is not finite (t0 = " +
                               fmt_num(a.t0_min, 6, 'g') + " min, t* = " + fmt_num(a.tstar_s, 6, 'g') +
                               " s, shear rate " + fmt_num(a.shear_rate_per_s, 6, 'g') + " 1/s)");

  if (a.json) {
    nlohmann::ordered_json j;
    // --- the stable keys (docs/CLI.md) ---
    j["x_h"] = sp.rest.x_h;
    j["x_d"] = sp.rest.x_d;
    j["x_f"] = sp.rest.x_f;
    j["eq12_exact"] = sp.eq12_exact.x_fa;
    j["eq12_printed"] = sp.eq12_printed.x_fa;
    j["eq10"] = sp.eq10.x_fa;
    j["ode_refloc"] = sp.ode_refloc.x_f;
    j["ode_norefloc"] = sp.ode_norefloc.x_f;
    j["k_nt"] = sp.k.k_nt_N_per_m;
    j["k_st"] = sp.k.k_st_N_per_m;
    j["clamped"] = sp.clamped;
    // --- context and details ---
    j["series"] = a.series;
    j["units"] = a.units;
    j["t0_min"] = a.t0_min;
    j["tstar_s"] = a.tstar_s;
    j["shear_rate_per_s"] = a.shear_rate_per_s;
    j["T_C"] = p.T_C;
    j["E_used_J_per_mol"] = sp.activation.E_used_J_per_mol;
    j["beta_per_s"] = sp.activation.beta_per_s;
    j["tau_B_s"] = sp.tau_B_s;
    j["rest_clamped"] = sp.rest.clamped;
    j["eq12_exact_raw"] = sp.eq12_exact.x_fa_raw;
    j["eq12_printed_raw"] = sp.eq12_printed.x_fa_raw;
    j["eq10_raw"] = sp.eq10.x_fa_raw;
    j["eq12_exact_clamped"] = sp.eq12_exact.clamped;
    j["eq12_printed_clamped"] = sp.eq12_printed.clamped;
    j["eq10_clamped"] = sp.eq10.clamped;
    j["ode_refloc_x_h"] = sp.ode_refloc.x_h;
    j["ode_refloc_x_d"] = sp.ode_refloc.x_d;
    j["ode_norefloc_x_h"] = sp.ode_norefloc.x_h;
    j["ode_norefloc_x_d"] = sp.ode_norefloc.x_d;
    j["version"] = thixodem::version;
    j["git_hash"] = thixodem::git_hash;
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  std::printf("thixodem kinetics point: %s, units %s, T = %g C\n", p.name.c_str(), a.units.c_str(), p.T_C);
  std::printf("%s | beta = %.4e 1/s | tau_B = %.4g s\n", activation_line(sp.activation).c_str(),
              sp.activation.beta_per_s, sp.tau_B_s);
  std::printf("rest t0 = %g min, then shear %g 1/s for t* = %g s (c = kappa*shear/cos = %.4e 1/s)\n\n",
              a.t0_min, a.shear_rate_per_s, a.tstar_s, kin::derive_rates(p).c_per_s(a.shear_rate_per_s));
  std::printf("rest state at t0 (Eqs 1/3/4)%s\n", sp.rest.clamped ? "  [clamped]" : "");
  std::printf("  x_h = %.10g   x_d = %.6e   x_f = %.10g\n\n", sp.rest.x_h, sp.rest.x_d, sp.rest.x_f);
  std::printf("flocculated fraction after t* (x_fa = N_fa/N):\n");
  auto row = [](const char* name, const kin::ShearClosedForm& f) {
    std::printf("  %-34s %14.10f", name, f.x_fa);
    if (f.clamped) std::printf("   [clamped; raw %.6g]", f.x_fa_raw);
    std::printf("\n");
  };
  row("Eq 12 exact (integral of Eq 11)", sp.eq12_exact);
  row("Eq 12 as printed", sp.eq12_printed);
  row("Eq 10 (exponential)", sp.eq10);
  std::printf("  %-34s %14.10f\n", "ODE, reflocculating (audit A4)", sp.ode_refloc.x_f);
  std::printf("  %-34s %14.10f\n\n", "ODE, no reflocculation", sp.ode_norefloc.x_f);
  std::printf("bond stiffness from Eq 12 exact (Eqs 16-17): k_nt = %.2f N/m, k_st = %.2f N/m\n",
              sp.k.k_nt_N_per_m, sp.k.k_st_N_per_m);
  std::printf("clamped: %s\n", sp.clamped ? "yes (a clamp acted; see [clamped] above)" : "no");
  return 0;
}

}  // namespace

void add_kinetics_command(CLI::App& root, int& exit_code) {
  CLI::App* kin_cmd = root.add_subcommand(
      "kinetics",
      "integrate a kinetics scenario (rest/shear schedule) and write DIR/kinetics.csv + .h5");
  auto run_args = std::make_shared<RunArgs>();
  kin_cmd->add_option("scenario", run_args->scenario,
                      "scenario file (TOML, docs/SCENARIO.md); default: the bundled "
                      "scenes/default.toml (series 1, 5 min rest, viscometer protocol)");
  CLI::Option* out_opt =
      kin_cmd->add_option("-o,--output-dir", run_args->out_dir,
                          "directory for kinetics.csv and kinetics.h5 (default: out/<scenario name>)");
  kin_cmd->add_flag("-q,--quiet", run_args->quiet, "write the files, print nothing");
  kin_cmd->require_subcommand(0, 1);

  CLI::App* point = kin_cmd->add_subcommand(
      "point", "one state point: rest state at t0, then t* seconds of shear at a constant rate");
  auto pa = std::make_shared<PointArgs>();
  point->add_option("--series", pa->series, "mortar of the paper: 1 (OPC), 2 (20 % fly ash), 3 (50 % slag)")
      ->required();
  point->add_option("--t0-min", pa->t0_min, "rest time t0 after mixing, min (>= 0)")->required();
  point->add_option("--tstar-s", pa->tstar_s, "shearing time t*, s (>= 0)")->required();
  point->add_option("--shear-rate", pa->shear_rate_per_s, "shear rate gamma_dot_0, 1/s (>= 0)")
      ->required();
  point->add_option("--T-C", pa->T_C, "temperature, degrees C (0 < T < 100; default: the series' 20)");
  point->add_option("--units", pa->units,
                    "unit reading: si (default) or paper-table (t in min, T in C inside kT)")
      ->check(CLI::IsMember({"si", "paper-table"}));
  point->add_flag("--json", pa->json, "print one JSON object (keys: docs/CLI.md)");

  point->callback([pa, &exit_code] { exit_code = run_point(*pa); });
  kin_cmd->callback([run_args, point, out_opt, &exit_code] {
    if (point->parsed()) return;
    run_args->out_dir_given = out_opt->count() > 0;
    exit_code = run_scenario(*run_args);
  });
}

}  // namespace thixodem::app
