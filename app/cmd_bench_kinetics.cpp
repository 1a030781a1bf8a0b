// `thixodem bench kinetics [-o DIR] [--json]`: the work–precision benchmark of the kinetics
// (not a test). kinetics::measure_work_precision runs the 10-segment rest/shear schedule (300 s rest
// from mixing, then the viscometer protocol 0.5 → 10 → 0.5 rpm, 30 s per level) of series 1 for
// rtol 1e-4 … 1e-12 with CVODE BDF and the GSL integrators, plus the closed forms' cost. This
// file prints the table, writes DIR/work_precision.csv (validation/plot_work_precision.py makes
// the PNG) and says whether the speed target holds: a 10-segment prediction at rtol 1e-8 in
// under 100 µs with an error under 1e-7 (CVODE).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/input_error.hpp"
#include "kinetics/paper_series.hpp"
#include "kinetics/work_precision.hpp"
#include "thixodem_version.hpp"

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;
namespace kin = thixodem::kinetics;

constexpr double target_rtol = 1e-8;
constexpr double target_us = 100.0;
constexpr double target_error = 1e-7;

struct BenchArgs {
  std::string out_dir = "out/bench-kinetics";
  bool json = false;
  std::vector<double> rtols;
  double min_seconds = 0.02;
  bool no_gsl = false;
  int series = 1;
};

std::string g17(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string to_csv(const kin::WorkPrecisionReport& r) {
  std::string s =
      "method,rtol,atol,max_error,error_vs_exact_rest,us_per_prediction,repeats,steps,rhs_evals,"
      "jac_evals,err_test_fails\n";
  for (const auto& row : r.rows) {
    s += "\"" + row.method + "\"," + g17(row.rtol) + "," + g17(row.atol) + "," + g17(row.max_error) +
         "," + g17(row.error_vs_exact_rest) + "," + g17(row.us_per_prediction) + "," +
         std::to_string(row.repeats) + "," + std::to_string(row.steps) + "," +
         std::to_string(row.rhs_evals) + "," + std::to_string(row.jac_evals) + "," +
         std::to_string(row.err_test_fails) + "\n";
  }
  return s;
}

// The integrator rows at the target rtol (CVODE first, as measured).
std::vector<const kin::WorkPrecisionRow*> target_rows(const kin::WorkPrecisionReport& r) {
  std::vector<const kin::WorkPrecisionRow*> out;
  for (const auto& row : r.rows)
    if (row.rtol > 0.0 && std::abs(row.rtol - target_rtol) <= 1e-3 * target_rtol) out.push_back(&row);
  return out;
}
bool meets_target(const kin::WorkPrecisionRow& row) {
  return row.us_per_prediction < target_us && row.max_error < target_error;
}

int run_bench(const BenchArgs& a) {
  if (a.out_dir.empty())
    throw io::InputError("command line", std::nullopt, "--output-dir",
                         "expected a directory name, got an empty string; leave -o out to write "
                         "to out/bench-kinetics");
  // The reference runs at rtol 1e-13; CVODE reports too much accuracy requested below it.
  for (double t : a.rtols)
    if (!(t >= 1e-13 && t <= 1e-3))
      throw io::InputError("command line", std::nullopt, "--rtols",
                           "expected relative tolerances in [1e-13, 1e-3], got " + g17(t));
  if (!(a.min_seconds >= 0.0 && a.min_seconds <= 60.0))
    throw io::InputError("command line", std::nullopt, "--min-seconds",
                         "expected a time in [0, 60] s per measured point, got " + g17(a.min_seconds));
  if (a.series < 1 || a.series > 3)
    throw io::InputError("command line", std::nullopt, "--series",
                         "expected 1, 2 or 3, got " + std::to_string(a.series));
  kin::WorkPrecisionOptions opt;
  if (!a.rtols.empty()) opt.rtols = a.rtols;
  opt.min_seconds_per_point = a.min_seconds;
  opt.include_gsl = !a.no_gsl;
  const kin::KineticParameters p = kin::paper_series(a.series);
  const kin::Schedule schedule = kin::default_work_precision_schedule();
  const kin::WorkPrecisionReport r = kin::measure_work_precision(p, schedule, opt);

  const fs::path csv = fs::path(a.out_dir) / "work_precision.csv";
  io::write_text_atomically(csv, to_csv(r));
  const auto at_target = target_rows(r);
  const kin::WorkPrecisionRow* cvode = nullptr;
  for (const auto* row : at_target)
    if (row->method == "cvode-bdf") cvode = row;
  const bool cvode_met = cvode && meets_target(*cvode);

  if (a.json) {
    nlohmann::ordered_json j;
    j["series"] = a.series;
    j["schedule"] = r.schedule_description;
    j["reference"] = r.reference_description;
    j["reference_spread"] = r.reference_spread;
    j["reference_error_vs_exact_rest"] = r.reference_error_vs_exact_rest;
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (const auto& row : r.rows)
      rows.push_back({{"method", row.method},
                      {"rtol", row.rtol},
                      {"atol", row.atol},
                      {"max_error", row.max_error},
                      {"error_vs_exact_rest", row.error_vs_exact_rest},
                      {"us_per_prediction", row.us_per_prediction},
                      {"repeats", row.repeats},
                      {"steps", row.steps},
                      {"rhs_evals", row.rhs_evals},
                      {"jac_evals", row.jac_evals},
                      {"err_test_fails", row.err_test_fails}});
    j["rows"] = rows;
    nlohmann::ordered_json per_method = nlohmann::ordered_json::array();
    for (const auto* row : at_target)
      per_method.push_back({{"method", row->method},
                            {"us_per_prediction", row->us_per_prediction},
                            {"max_error", row->max_error},
                            {"met", meets_target(*row)}});
    j["target"] = {{"rtol", target_rtol},
                   {"max_us_per_prediction", target_us},
                   {"max_error", target_error},
                   {"measured", cvode != nullptr},
                   {"met", cvode_met},  // for CVODE BDF, the project's integrator
                   {"methods", per_method}};
    j["csv"] = csv.string();
    j["version"] = thixodem::version;
    j["git_hash"] = thixodem::git_hash;
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  std::printf("thixodem bench kinetics: work-precision of the population ODE, %s\n",
              p.name.c_str());
  std::printf("schedule:  %s\n", r.schedule_description.c_str());
  std::printf("reference: %s\n", r.reference_description.c_str());
  std::printf("           spread CVODE vs rk8pd at the reference tolerance: %.3g; reference error "
              "vs exact rest state: %.3g\n\n",
              r.reference_spread, r.reference_error_vs_exact_rest);
  std::printf("%-32s %8s %8s %11s %11s %12s %8s %7s %7s %6s %6s\n", "method", "rtol", "atol",
              "max error", "err(rest)", "us/predict", "repeats", "steps", "RHS", "Jac", "fails");
  // NaN marks "no reference for this row" (closed forms of a different model): print "-".
  auto e3 = [](double x) {
    char b[32];
    if (std::isnan(x)) return std::string("-");
    std::snprintf(b, sizeof b, "%.3e", x);
    return std::string(b);
  };
  auto tol = [](double x) {
    char b[32];
    if (x == 0.0) return std::string("-");
    std::snprintf(b, sizeof b, "%.0e", x);
    return std::string(b);
  };
  for (const auto& row : r.rows) {
    std::printf("%-32.32s %8s %8s %11s %11s %12.2f %8ld %7ld %7ld %6ld %6ld\n", row.method.c_str(),
                tol(row.rtol).c_str(), tol(row.atol).c_str(), e3(row.max_error).c_str(),
                e3(row.error_vs_exact_rest).c_str(), row.us_per_prediction, row.repeats, row.steps,
                row.rhs_evals, row.jac_evals, row.err_test_fails);
  }
  std::printf("\nspeed target: 10-segment prediction at rtol %g in < %g us with error < %g:\n",
              target_rtol, target_us, target_error);
  if (at_target.empty()) std::printf("  not measured (rtol %g not in --rtols)\n", target_rtol);
  for (const auto* row : at_target)
    std::printf("  %-12s %9.2f us, error %.3g: %s\n", row->method.c_str(), row->us_per_prediction,
                row->max_error, meets_target(*row) ? "met" : "NOT met");
  std::printf("wrote %s (plot: /usr/bin/python3 validation/plot_work_precision.py %s)\n",
              csv.string().c_str(), csv.string().c_str());
  return 0;
}

}  // namespace

void add_bench_kinetics_command(CLI::App& bench, int& exit_code) {
  CLI::App* cmd = bench.add_subcommand(
      "kinetics",
      "work-precision of the population ODE (CVODE BDF vs GSL) on a 10-segment rest/shear "
      "schedule; writes DIR/work_precision.csv");
  auto a = std::make_shared<BenchArgs>();
  cmd->add_option("-o,--output-dir", a->out_dir, "directory for work_precision.csv")
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "print the table as one JSON object");
  cmd->add_option("--rtols", a->rtols,
                  "relative tolerances to measure (default 1e-4 ... 1e-12, one per decade)")
      ->delimiter(',');
  cmd->add_option("--min-seconds", a->min_seconds,
                  "repeat each prediction for at least this long, s (timing resolution)")
      ->capture_default_str();
  cmd->add_flag("--no-gsl", a->no_gsl, "CVODE and closed forms only");
  cmd->add_option("--series", a->series, "mortar of the paper (1, 2 or 3)")->capture_default_str();
  cmd->callback([a, &exit_code] { exit_code = run_bench(*a); });
}

}  // namespace thixodem::app
