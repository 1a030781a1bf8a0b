// `thixodem verify eq12 [--json] [--points]`: the verification use-case of Eq 12.
// Over series 1–3 × t0 × t* × shear rate × both unit readings, kinetics::verify_eq12 compares
// the printed Eq 12, its exact closed form (the integral of Eq 11), GSL QAG quadrature of Eq 11
// and CVODE on Eq 11. This file only formats the report: maximum deviations and where they
// occur, the printed form's errata term by term (audit A2), the audit's named checks (P3–P5)
// and the tolerances. Exit status 1 when the exact closed form and the numerical integrations
// disagree beyond the stated tolerance (report.pass == false), 0 otherwise.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "kinetics/verify_eq12.hpp"
#include "thixodem_version.hpp"

namespace thixodem::app {
namespace {
namespace kin = thixodem::kinetics;

std::string num(double x, const char* conv = "g", int digits = 4) {
  char buf[64];
  if (conv[0] == 'e')
    std::snprintf(buf, sizeof buf, "%.*e", digits, x);
  else if (conv[0] == 'f')
    std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  else
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

std::string join(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += (s.empty() ? "" : ", ") + num(x, "g", 6);
  return "{" + s + "}";
}

std::string where(const kin::Eq12VerifyReport& r, int index) {
  if (index < 0 || static_cast<std::size_t>(index) >= r.points.size()) return "-";
  const auto& p = r.points[static_cast<std::size_t>(index)];
  return "S" + std::to_string(p.series) + " t0=" + num(p.t0_min, "g", 6) + " min t*=" +
         num(p.tstar_s, "g", 6) + " s shear=" + num(p.shear_rate_per_s, "g", 6) + " 1/s";
}

nlohmann::ordered_json where_json(const kin::Eq12VerifyReport& r, const kin::Eq12Extreme& e) {
  nlohmann::ordered_json j;
  j["value"] = e.value;
  if (e.index >= 0 && static_cast<std::size_t>(e.index) < r.points.size()) {
    const auto& p = r.points[static_cast<std::size_t>(e.index)];
    j["series"] = p.series;
    j["t0_min"] = p.t0_min;
    j["tstar_s"] = p.tstar_s;
    j["shear_rate_per_s"] = p.shear_rate_per_s;
  }
  return j;
}

nlohmann::ordered_json point_json(const kin::Eq12GridPoint& p) {
  nlohmann::ordered_json j;
  j["series"] = p.series;
  j["units"] = kin::unit_reading_name(p.units);
  j["t0_min"] = p.t0_min;
  j["tstar_s"] = p.tstar_s;
  j["shear_rate_per_s"] = p.shear_rate_per_s;
  j["c_per_s"] = p.c_per_s;
  j["x_f_t0"] = p.x_f_t0;
  j["exact"] = p.exact;
  j["printed"] = p.printed;
  j["quadrature"] = p.quadrature;
  j["quadrature_error_estimate"] = p.quadrature_error_estimate;
  j["cvode"] = p.cvode;
  j["eq10"] = p.eq10;
  j["exact_would_clamp"] = p.exact_would_clamp;
  j["printed_would_clamp"] = p.printed_would_clamp;
  j["err_beta_terms"] = p.err_beta_terms;
  j["err_log_upper"] = p.err_log_upper;
  j["err_log_lower"] = p.err_log_lower;
  j["errata_sum_residual"] = p.errata_sum_residual;
  return j;
}

int print_json(const kin::Eq12VerifyReport& r, bool with_points) {
  nlohmann::ordered_json j;
  const auto& o = r.options;
  j["pass"] = r.pass;
  j["failures"] = r.failures;
  j["tolerances"] = {{"quadrature_vs_exact", o.tol_quadrature},
                     {"cvode_vs_exact", o.tol_cvode},
                     {"initial_condition", o.tol_initial}};
  j["grid"] = {{"series", o.series},
               {"t0_min", o.t0_min},
               {"tstar_s", o.tstar_s},
               {"shear_rate_per_s", o.shear_rate_per_s},
               {"points", r.points.size()}};
  j["cvode"] = {{"rtol", o.cvode_rtol}, {"atol", o.cvode_atol}};
  nlohmann::ordered_json sums = nlohmann::ordered_json::array();
  for (const auto& s : r.summaries) {
    nlohmann::ordered_json js;
    js["units"] = kin::unit_reading_name(s.units);
    js["points"] = s.points;
    js["quadrature_vs_exact"] = where_json(r, s.quadrature_vs_exact);
    js["cvode_vs_exact"] = where_json(r, s.cvode_vs_exact);
    js["quadrature_vs_cvode"] = where_json(r, s.quadrature_vs_cvode);
    js["printed_vs_exact"] = where_json(r, s.printed_vs_exact);
    js["initial_condition_exact"] = where_json(r, s.initial_condition_exact);
    js["initial_condition_printed"] = where_json(r, s.initial_condition_printed);
    js["printed_max_value"] = where_json(r, s.printed_above_one);
    js["errata_sum_residual"] = where_json(r, s.errata_sum_residual);
    js["exact_clamps"] = s.exact_clamps;
    js["printed_clamps"] = s.printed_clamps;
    if (s.printed_vs_exact.index >= 0) {
      const auto& p = r.points[static_cast<std::size_t>(s.printed_vs_exact.index)];
      js["errata_at_largest_deviation"] = {{"beta_terms_missing_N", p.err_beta_terms},
                                           {"log_upper_missing_N", p.err_log_upper},
                                           {"log_lower_extra_Nd0_over_N", p.err_log_lower},
                                           {"printed_minus_exact", p.printed - p.exact},
                                           {"residual", p.errata_sum_residual}};
    }
    sums.push_back(js);
  }
  j["readings"] = sums;
  nlohmann::ordered_json checks = nlohmann::ordered_json::array();
  for (const auto& c : r.audit_checks)
    checks.push_back({{"name", c.name},
                      {"expected", c.expected},
                      {"found", c.found},
                      {"tolerance", c.tolerance},
                      {"pass", c.pass}});
  j["audit_checks"] = checks;
  if (with_points) {
    nlohmann::ordered_json pts = nlohmann::ordered_json::array();
    for (const auto& p : r.points) pts.push_back(point_json(p));
    j["points"] = pts;
  }
  j["version"] = thixodem::version;
  j["git_hash"] = thixodem::git_hash;
  std::cout << j.dump(2) << "\n";
  return r.pass ? 0 : 1;
}

int print_text(const kin::Eq12VerifyReport& r) {
  const auto& o = r.options;
  std::printf("thixodem verify eq12: Eq 12 printed | exact closed form | GSL QAG quadrature of Eq 11 | "
              "CVODE on Eq 11\n");
  std::string readings;
  for (auto u : o.readings) readings += (readings.empty() ? "" : ", ") + std::string(kin::unit_reading_name(u));
  std::printf("grid: series %s x t0 %s min x t* %s s x shear %s 1/s x readings {%s} = %zu points\n",
              [&] {
                std::string s;
                for (int x : o.series) s += (s.empty() ? "" : ", ") + std::to_string(x);
                return "{" + s + "}";
              }()
                  .c_str(),
              join(o.t0_min).c_str(), join(o.tstar_s).c_str(), join(o.shear_rate_per_s).c_str(),
              readings.c_str(), r.points.size());
  std::printf("values: raw (unclamped) flocculated fractions N_fa/N; CVODE at rtol %g, atol %g\n",
              o.cvode_rtol, o.cvode_atol);
  std::printf("tolerances: |quadrature - exact| <= %g, |CVODE - exact| <= %g, "
              "|exact(t*=0) - x_f(t0)| <= %g\n",
              o.tol_quadrature, o.tol_cvode, o.tol_initial);

  for (const auto& s : r.summaries) {
    std::printf("\nreading %s (%ld points; clamps the library would apply: exact %ld, printed %ld)\n",
                kin::unit_reading_name(s.units), s.points, s.exact_clamps, s.printed_clamps);
    std::printf("  %-36s %12s  %-44s %s\n", "comparison", "max |dev|", "where", "tolerance");
    auto line = [&](const char* name, const kin::Eq12Extreme& e, const std::string& tol) {
      std::printf("  %-36s %12s  %-44s %s\n", name, num(e.value, "e", 3).c_str(),
                  where(r, e.index).c_str(), tol.c_str());
    };
    auto verdict = [](double v, double tol) {
      return num(tol, "g", 3) + (v <= tol ? "  ok" : "  EXCEEDED");
    };
    line("quadrature vs exact", s.quadrature_vs_exact, verdict(s.quadrature_vs_exact.value, o.tol_quadrature));
    line("CVODE vs exact", s.cvode_vs_exact, verdict(s.cvode_vs_exact.value, o.tol_cvode));
    line("quadrature vs CVODE", s.quadrature_vs_cvode, "(information)");
    line("exact: initial condition defect", s.initial_condition_exact,
         verdict(s.initial_condition_exact.value, o.tol_initial));
    line("printed vs exact (the errata)", s.printed_vs_exact, "(erratum, audit A2)");
    line("printed: initial condition defect", s.initial_condition_printed, "(erratum #6)");
    std::printf("  %-36s %12s  %-44s %s\n", "printed: largest value", num(s.printed_above_one.value, "f", 6).c_str(),
                where(r, s.printed_above_one.index).c_str(),
                s.printed_above_one.value > 1.0 ? "(> 1: impossible)" : "(<= 1)");
    line("errata terms: sum residual", s.errata_sum_residual, "(decomposition check)");
  }

  std::printf("\nerrata of the printed Eq 12 (audit A2), printed - exact split into its terms at the "
              "largest deviation of each reading (fractions of N):\n");
  std::printf("  %-62s", "term");
  for (const auto& s : r.summaries) std::printf(" %14s", kin::unit_reading_name(s.units));
  std::printf("\n");
  struct Term {
    const char* name;
    double kin::Eq12GridPoint::*field;
  };
  const Term terms[] = {
      {"#1+#2 factor N missing on beta t0 t* and beta t*^2/2", &kin::Eq12GridPoint::err_beta_terms},
      {"#3 factor N missing on the upper-limit log ln U", &kin::Eq12GridPoint::err_log_upper},
      {"#4 extra factor N_d0/N on the lower-limit log ln L", &kin::Eq12GridPoint::err_log_lower},
  };
  auto at_worst = [&](const kin::Eq12ReadingSummary& s) -> const kin::Eq12GridPoint* {
    if (s.printed_vs_exact.index < 0) return nullptr;
    return &r.points[static_cast<std::size_t>(s.printed_vs_exact.index)];
  };
  for (const auto& t : terms) {
    std::printf("  %-62s", t.name);
    for (const auto& s : r.summaries) {
      const auto* p = at_worst(s);
      std::printf(" %14s", p ? num(p->*t.field, "e", 4).c_str() : "-");
    }
    std::printf("\n");
  }
  std::printf("  %-62s", "printed - exact");
  for (const auto& s : r.summaries) {
    const auto* p = at_worst(s);
    std::printf(" %14s", p ? num(p->printed - p->exact, "e", 4).c_str() : "-");
  }
  std::printf("\n");
  for (const auto& s : r.summaries)
    std::printf("  %s: at %s\n", kin::unit_reading_name(s.units), where(r, s.printed_vs_exact.index).c_str());
  std::printf("  (#5: ln U and ln L keep unequal coefficients, so a log of a dimensional quantity "
              "survives;\n   #6: the printed form misses its own initial condition; #7: A_m is A_cm)\n");

  if (!r.audit_checks.empty()) {
    std::printf("\naudit checks re-derived:\n");
    std::printf("  %-74s %13s %15s %10s\n", "check", "expected", "found", "tolerance");
    for (const auto& c : r.audit_checks)
      std::printf("  %-74s %13s %15s %10s  %s\n", c.name.c_str(), num(c.expected, "g", 8).c_str(),
                  num(c.found, "g", 8).c_str(), num(c.tolerance, "g", 2).c_str(),
                  c.pass ? "ok" : "FAIL");
  }

  if (r.pass) {
    std::printf("\nresult: PASS - the exact closed form and both numerical integrations agree within "
                "the stated tolerances\n");
    return 0;
  }
  std::printf("\nresult: FAIL\n");
  for (const auto& f : r.failures) std::printf("  %s\n", f.c_str());
  return 1;
}

}  // namespace

void add_verify_command(CLI::App& root, int& exit_code) {
  CLI::App* verify = root.add_subcommand("verify", "verification use-cases (exit 1 on failure)");
  verify->require_subcommand(1);
  CLI::App* eq12 = verify->add_subcommand(
      "eq12",
      "Eq 12 printed vs exact closed form vs GSL quadrature vs CVODE over series 1-3 x t0 x t* x "
      "shear rate, in both unit readings; exit 1 if exact and numerical disagree beyond tolerance");
  auto json = std::make_shared<bool>(false);
  auto points = std::make_shared<bool>(false);
  eq12->add_flag("--json", *json, "print the report as one JSON object (keys: docs/CLI.md)");
  eq12->add_flag("--points", *points, "with --json: include every grid point");
  eq12->callback([json, points, &exit_code] {
    const kin::Eq12VerifyReport report = kin::verify_eq12();
    exit_code = *json ? print_json(report, *points) : print_text(report);
  });
}

}  // namespace thixodem::app
