// The kinetics scenario format (io/scenario_kinetics.hpp, docs/SCENARIO.md): what it accepts,
// and every class of bad input — missing/unknown keys, wrong types, negative or zero
// times, temperatures below freezing, N <= 0, an empty schedule — reported with the file, the
// line, the key and what was expected.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <string>

#include "io/input_error.hpp"
#include "io/scenario_kinetics.hpp"
#include "kinetics/paper_series.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"

using thixodem::io::InputError;
using thixodem::io::KineticsScenario;
using thixodem::io::parse_kinetics_scenario;
using thixodem::io::read_kinetics_scenario;
namespace kin = thixodem::kinetics;

namespace {

// A complete custom scenario (no series); line numbers below refer to this text.
const std::string custom =
    "units = \"si\"\n"                 // 1
    "\n"                               // 2
    "[mortar]\n"                       // 3
    "E_J_per_mol = 44977\n"            // 4
    "t_i_min = 360\n"                  // 5
    "T_C = 20\n"                       // 6
    "N = 5e17\n"                       // 7
    "eta_Pa_s = 0.001\n"               // 8
    "kappa = 6.25e-5\n"                // 9
    "k_n0_N_per_m = 1000\n"            // 10
    "k_s0_N_per_m = 400\n"             // 11
    "dk_n_N_per_m = 3966\n"            // 12
    "dk_s_N_per_m = 1305\n"            // 13
    "\n"                               // 14
    "[[schedule]]\n"                   // 15
    "label = \"rest\"\n"               // 16
    "duration_min = 5\n"               // 17
    "\n"                               // 18
    "[[schedule]]\n"                   // 19
    "duration_s = 30\n"                // 20
    "rotor_rpm = 10\n";                // 21

// `custom` with the first occurrence of `from` replaced by `to`.
std::string with(const std::string& from, const std::string& to, std::string text = custom) {
  const auto pos = text.find(from);
  REQUIRE(pos != std::string::npos);
  text.replace(pos, from.size(), to);
  return text;
}

InputError error_for(const std::string& text) {
  try {
    parse_kinetics_scenario(text, "bad.toml");
  } catch (const InputError& e) {
    return e;
  }
  FAIL("scenario accepted, expected an InputError:\n" << text);
  throw std::logic_error("unreachable");
}

// The four things every message must name.
void check_message(const InputError& e, long line, const std::string& key, const std::string& expectation) {
  INFO(e.what());
  CHECK(e.file() == "bad.toml");
  REQUIRE(e.line().has_value());
  CHECK(*e.line() == line);
  CHECK(e.key() == key);
  const std::string what = e.what();
  CHECK(what.find("bad.toml:" + std::to_string(line) + ": key '" + key + "'") == 0);
  CHECK(what.find(expectation) != std::string::npos);
}

std::string source_path(const std::string& rel) { return std::string(THIXODEM_SOURCE_DIR) + "/" + rel; }

void check_same_parameters(const kin::KineticParameters& a, const kin::KineticParameters& b) {
  CHECK(a.name == b.name);
  REQUIRE(a.E_J_per_mol.has_value() == b.E_J_per_mol.has_value());
  if (a.E_J_per_mol) CHECK(*a.E_J_per_mol == *b.E_J_per_mol);
  CHECK(a.t_i_min == b.t_i_min);
  CHECK(a.T_C == b.T_C);
  CHECK(a.N == b.N);
  CHECK(a.N_d0 == b.N_d0);
  CHECK(a.eta_Pa_s == b.eta_Pa_s);
  CHECK(a.kappa == b.kappa);  // the scenes print the same double (repr of λ / A_cm)
  CHECK(a.cos_theta_cm0 == b.cos_theta_cm0);
  CHECK(a.k_n0_N_per_m == b.k_n0_N_per_m);
  CHECK(a.k_s0_N_per_m == b.k_s0_N_per_m);
  CHECK(a.dk_n_N_per_m == b.dk_n_N_per_m);
  CHECK(a.dk_s_N_per_m == b.dk_s_N_per_m);
  CHECK(a.units == b.units);
  REQUIRE(a.mix.has_value() == b.mix.has_value());
  if (a.mix) {
    CHECK(a.mix->P_C3A == b.mix->P_C3A);
    CHECK(a.mix->P_C4AF == b.mix->P_C4AF);
    CHECK(a.mix->B_m2_per_kg == b.mix->B_m2_per_kg);
    CHECK(a.mix->P_FA == b.mix->P_FA);
    CHECK(a.mix->P_FA_CaO == b.mix->P_FA_CaO);
    CHECK(a.mix->P_slag == b.mix->P_slag);
  }
}

}  // namespace

TEST_CASE("scenario: a complete custom mortar is read with its units and defaults") {
  const KineticsScenario sc = parse_kinetics_scenario(custom, "ok.toml");
  CHECK_FALSE(sc.series.has_value());
  const auto& p = sc.parameters;
  CHECK(p.E_J_per_mol == 44977.0);
  CHECK(p.t_i_min == 360.0);
  CHECK(p.N_d0 == p.N);           // default: the rest starts right after mixing
  CHECK(p.cos_theta_cm0 == 1.0);  // audit convention 2
  CHECK(p.units == kin::UnitReading::si);
  REQUIRE(sc.schedule.segments.size() == 2);
  CHECK(sc.schedule.t_start_s == 0.0);
  CHECK(sc.schedule.segments[0].duration_s == 300.0);  // duration_min = 5
  CHECK(sc.schedule.segments[0].is_rest());
  // 10 rpm → γ̇ = 2ω = 4π·10/60 = 2.0944 1/s (audit B4 assumption, recorded)
  CHECK(sc.schedule.segments[1].shear_rate_start_per_s == Approx(4.0 * std::numbers::pi * 10.0 / 60.0));
  CHECK(sc.schedule.segments[1].shear_rate_start_per_s == Approx(2.094).epsilon(1e-3));
  CHECK(sc.schedule.segments[1].label == "10 rpm");
  CHECK(sc.assumptions.size() == 1);
  CHECK(sc.ode.reflocculate);
  CHECK(sc.output.N_star == 5903);
  CHECK(sc.text == custom);
}

TEST_CASE("scenario: the B-type viscometer conversion is gamma_dot = 2 omega (audit B4)") {
  CHECK(thixodem::io::shear_rate_from_rpm(0.5) == Approx(0.10472).epsilon(1e-4));
  CHECK(thixodem::io::shear_rate_from_rpm(10.0) == Approx(2.0944).epsilon(1e-4));
  CHECK(thixodem::io::shear_rate_from_rpm(0.0) == 0.0);
}

TEST_CASE("scenario: series with overrides and paper-table units and ramps and ODE and output options") {
  const std::string text =
      "series = 2\nunits = \"paper-table\"\nt_start_min = 10\n"
      "[mortar]\nT_C = 35\n"
      "[ode]\nreflocculate = false\nhydration_draw = \"proportional\"\nrtol = 1e-6\natol = 1e-16\n"
      "[output]\ninterval_s = 20\ntimes_min = [10.5]\nN_star = 4378\n"
      "[[schedule]]\nduration_s = 60\nshear_rate_per_s = 1\nshear_rate_end_per_s = 3\n"
      "[[schedule]]\nduration_s = 30\nrotor_rpm = 1\nrotor_rpm_end = 2\n";
  const KineticsScenario sc = parse_kinetics_scenario(text, "ok.toml");
  REQUIRE(sc.series == 2);
  kin::KineticParameters expected = kin::paper_series(2);
  expected.T_C = 35.0;
  expected.units = kin::UnitReading::paper_table;
  check_same_parameters(sc.parameters, expected);
  CHECK(sc.schedule.t_start_s == 600.0);
  CHECK(sc.schedule.segments[0].shear_rate_end_per_s == 3.0);
  CHECK(sc.schedule.segments[0].label == "1 1/s ramp");
  CHECK(sc.schedule.segments[1].shear_rate_end_per_s == Approx(thixodem::io::shear_rate_from_rpm(2.0)));
  CHECK_FALSE(sc.ode.reflocculate);
  CHECK(sc.ode.hydration_draw == "proportional");
  CHECK(sc.ode.rtol == 1e-6);
  CHECK(sc.output.N_star == 4378);
  // start, every 20 s inside each segment, segment ends, plus 10.5 min = 630 s
  const std::vector<double> t = thixodem::io::kinetics_output_times(sc);
  const std::vector<double> expected_t{600, 620, 630, 640, 660, 680, 690};
  REQUIRE(t.size() == expected_t.size());
  for (std::size_t i = 0; i < t.size(); ++i) CHECK(t[i] == Approx(expected_t[i]));
}

TEST_CASE("scenario: Eq 2 mix design instead of a given E and neither is an error") {
  const std::string mix = with("E_J_per_mol = 44977\n", "",
                               custom + "\n[mortar.mix]\nP_C3A = 0.09\nP_C4AF = 0.09\nB_m2_per_kg = 356\n");
  const KineticsScenario sc = parse_kinetics_scenario(mix, "ok.toml");
  CHECK_FALSE(sc.parameters.E_J_per_mol.has_value());
  REQUIRE(sc.parameters.mix.has_value());
  CHECK(sc.parameters.mix->P_FA == 0.0);
  check_message(error_for(with("E_J_per_mol = 44977\n", "")), 3, "mortar.E_J_per_mol",
                "expected an activation energy > 0 (J/mol) or a [mortar.mix] table");
}

TEST_CASE("scenario bad input: missing required keys") {
  check_message(error_for(with("t_i_min = 360\n", "")), 3, "mortar.t_i_min",
                "missing required key in [mortar]; expected an initial setting time in [0.01, 1e+06] min");
  check_message(error_for(with("duration_s = 30\n", "")), 19, "schedule[2].duration_s",
                "missing required key in [[schedule]] entry 2; expected one of duration_s or duration_min");
  // a misspelt required key: the message points at the typo
  check_message(error_for(with("duration_s = 30\n", "duraton_s = 30\n")), 19, "schedule[2].duration_s",
                "(found 'duraton_s' on line 20: a typo?)");
  check_message(error_for("units = \"si\"\n\n[[schedule]]\nduration_s = 1\n"), 1, "mortar",
                "expected a [mortar] table or series = 1, 2 or 3");
}

TEST_CASE("scenario bad input: unknown keys (typos) with the accepted keys") {
  const InputError e = error_for(with("duration_s = 30\n", "duration_s = 30\nrotor_rmp_end = 20\n"));
  check_message(e, 21, "schedule[2].rotor_rmp_end", "unknown key in [[schedule]] entry 2; expected one of:");
  CHECK(std::string(e.what()).find("(did you mean 'rotor_rpm_end'?)") != std::string::npos);
  check_message(error_for(with("T_C = 20\n", "T_c = 20\n")), 3, "mortar.T_C",
                "missing required key in [mortar]; expected a temperature above freezing and below "
                "boiling (0 < T_C < 100 °C) (found 'T_c' on line 6: a typo?)");
  check_message(error_for(with("T_C = 20\n", "T_C = 20\ncos_theta_cmo = 1\n")), 7,
                "mortar.cos_theta_cmo", "did you mean 'cos_theta_cm0'?");
  check_message(error_for("seires = 1\n" + custom), 1, "seires", "unknown key in top level");
  check_message(error_for(custom + "[ode]\nrtoll = 1e-6\n"), 23, "ode.rtoll", "did you mean 'rtol'?");
}

TEST_CASE("scenario bad input: wrong types") {
  check_message(error_for(with("N = 5e17", "N = \"many\"")), 7, "mortar.N",
                "expected a number of particles (a concentration) in (0, 1e+30] m^-3, got a string (\"many\")");
  check_message(error_for(with("units = \"si\"", "units = \"SI\"")), 1, "units",
                "expected one of \"si\", \"paper-table\", got a string (\"SI\")");
  check_message(error_for("series = 1.0\n[[schedule]]\nduration_s = 1\n"), 1, "series",
                "expected 1, 2 or 3 (Tables 2-4), got a floating-point number (1)");
  check_message(error_for(custom.substr(0, custom.find("[[schedule]]")) + "[schedule]\nduration_s = 30\n"),
                15, "schedule", "expected an array of tables ([[schedule]] entries), got a table");
  check_message(error_for(custom + "[ode]\nreflocculate = 1\n"), 23, "ode.reflocculate",
                "expected a boolean (true or false), got an integer (1)");
}

TEST_CASE("scenario bad input: negative or zero times") {
  check_message(error_for(with("duration_s = 30", "duration_s = -30")), 20, "schedule[2].duration_s",
                "expected a duration in [1e-06, 1e+07] s, got an integer (-30)");
  check_message(error_for(with("duration_min = 5", "duration_min = 0")), 17, "schedule[1].duration_min",
                "expected a duration in [1.66667e-08, 166667] min, got an integer (0)");
  check_message(error_for(with("t_i_min = 360", "t_i_min = 0")), 5, "mortar.t_i_min",
                "expected an initial setting time in [0.01, 1e+06] min, got an integer (0)");
  check_message(error_for("t_start_min = -1\n" + custom), 1, "t_start_min",
                "expected a time after mixing in [0, 166667] min, got an integer (-1)");
  check_message(error_for(custom + "[output]\ntimes_s = [10, -1]\n"), 23, "output.times_s[2]",
                "expected times within the schedule [0, 330] s after mixing, got an integer (-1)");
  check_message(error_for(custom + "[output]\ninterval_s = 0\n"), 23, "output.interval_s",
                "expected an interval in [1e-06, 1e+07] s");
}

TEST_CASE("scenario bad input: temperatures at or below freezing") {
  check_message(error_for(with("T_C = 20", "T_C = -5")), 6, "mortar.T_C",
                "expected a temperature above freezing and below boiling (0 < T_C < 100 °C), got an integer (-5)");
  check_message(error_for(with("T_C = 20", "T_C = 0.0")), 6, "mortar.T_C", "above freezing");
  check_message(error_for("series = 1\n[mortar]\nT_C = -0.5\n[[schedule]]\nduration_s = 1\n"), 3,
                "mortar.T_C", "above freezing");
}

TEST_CASE("scenario bad input: N <= 0 and N_d0 above N") {
  check_message(error_for(with("N = 5e17", "N = 0")), 7, "mortar.N",
                "expected a number of particles (a concentration) in (0, 1e+30] m^-3");
  check_message(error_for(with("N = 5e17", "N = -1e17")), 7, "mortar.N", "got a floating-point number (-1e+17)");
  check_message(error_for(with("N = 5e17\n", "N = 5e17\nN_d0 = 6e17\n")), 8, "mortar.N_d0",
                "expected a number in (0, N]");
}

TEST_CASE("scenario bad input: empty or missing schedule") {
  const std::string no_schedule = custom.substr(0, custom.find("[[schedule]]"));
  check_message(error_for(no_schedule), 1, "schedule", "expected at least one [[schedule]] entry");
  check_message(error_for("schedule = []\n" + no_schedule), 1, "schedule",
                "expected at least one [[schedule]] entry, got an empty array");
  // written after [mortar], the array belongs to [mortar] (TOML rule): the message says so
  check_message(error_for(no_schedule + "schedule = [{ duration_s = 1 }]\n"), 15, "mortar.schedule",
                "is a top-level key, but it comes after the [mortar] header");
}

TEST_CASE("scenario bad input: shear specification conflicts and ramps without start and percent fractions") {
  check_message(error_for(with("rotor_rpm = 10", "rotor_rpm = 10\nshear_rate_per_s = 2")), 22,
                "schedule[2].shear_rate_per_s", "conflicts with 'rotor_rpm'");
  check_message(error_for(with("duration_min = 5", "duration_min = 5\nrotor_rpm_end = 3")), 18,
                "schedule[1].rotor_rpm_end", "a ramp end needs its start");
  check_message(error_for(with("rotor_rpm = 10", "rotor_rpm = 10\nshear_rate_end_per_s = 3")), 22,
                "schedule[2].shear_rate_end_per_s", "same unit as its start");
  check_message(error_for(custom + "[mortar.mix]\nP_C3A = 9\nP_C4AF = 0.09\nB_m2_per_kg = 356\n"), 23,
                "mortar.mix.P_C3A", "a mass fraction in (0, 1] (9 % -> 0.09)");
  check_message(error_for("series = 4\n[[schedule]]\nduration_s = 1\n"), 1, "series", "expected 1, 2 or 3");
  check_message(error_for(with("rotor_rpm = 10", "rotor_rpm = -1")), 21, "schedule[2].rotor_rpm",
                "expected a rotor speed in [0, 4.77465e+06] rpm (a shear rate up to 1e+06 1/s)");
}

TEST_CASE("scenario bad input: syntax errors and missing files") {
  const InputError e = error_for(with("kappa = 6.25e-5", "kappa = = 6.25e-5"));
  CHECK(e.line() == 9);
  CHECK(std::string(e.what()).find("bad.toml:9: TOML syntax error") == 0);
  CHECK_THROWS_AS(read_kinetics_scenario("/nonexistent/scenario.toml"), InputError);
}

TEST_CASE("bundled paper scenes match paper_series in every value (Tables 2-4)") {
  for (int n = 1; n <= 3; ++n) {
    INFO("series " << n);
    const KineticsScenario sc = read_kinetics_scenario(source_path("scenes/paper/series" + std::to_string(n) + ".toml"));
    CHECK_FALSE(sc.series.has_value());  // the scenes spell every value out
    check_same_parameters(sc.parameters, kin::paper_series(n));
    // 9 speed levels per test; S1/S2: tests at 0, 5, 10 min; S3: at 0, 10, 20, 30 min (Table 2 Δt)
    const std::size_t tests = n == 3 ? 4 : 3;
    CHECK(sc.schedule.segments.size() == tests * 9 + (tests - 1));
    const double dt_min = kin::paper_table2(n).rest_interval_min;
    // test k starts at (k-1)·Δt after mixing: the end of the last test is (tests-1)·Δt + 270 s
    CHECK(sc.schedule.t_end_s() == Approx(static_cast<double>(tests - 1) * dt_min * 60.0 + 270.0));
  }
}

TEST_CASE("bundled default scene: series 1 and 5 min rest and then the 9-level viscometer protocol") {
  const KineticsScenario sc = read_kinetics_scenario(source_path("scenes/default.toml"));
  REQUIRE(sc.series == 1);
  check_same_parameters(sc.parameters, kin::paper_series(1));
  REQUIRE(sc.schedule.segments.size() == 10);
  CHECK(sc.schedule.segments[0].is_rest());
  CHECK(sc.schedule.segments[0].duration_s == 300.0);
  const double rpm[] = {0.5, 1, 2.5, 5, 10, 5, 2.5, 1, 0.5};
  for (int i = 0; i < 9; ++i) {
    const auto& s = sc.schedule.segments[static_cast<std::size_t>(i + 1)];
    CHECK(s.duration_s == 30.0);
    CHECK(s.shear_rate_start_per_s == Approx(4.0 * std::numbers::pi * rpm[i] / 60.0));
  }
}

TEST_CASE("scenario: closed-form segment options reach the integrator and agree with CVODE") {
  const std::string base =
      "series = 1\nt_start_min = 5\n"
      "[[schedule]]\nduration_s = 30\nshear_rate_per_s = 2\n"
      "[[schedule]]\nduration_s = 60\n"
      "[[schedule]]\nduration_s = 30\nshear_rate_per_s = 10\n";
  const KineticsScenario defaults = parse_kinetics_scenario(base, "ok.toml");
  CHECK(defaults.ode.closed_form_rests);
  CHECK_FALSE(defaults.ode.closed_form_shear);
  const KineticsScenario exact = parse_kinetics_scenario(
      base + "[ode]\nclosed_form_shear = true\nclosed_form_rests = true\n", "ok.toml");
  CHECK(exact.ode.closed_form_shear);
  const KineticsScenario ode_only = parse_kinetics_scenario(
      base + "[ode]\nclosed_form_rests = false\nrtol = 1e-11\natol = 1e-16\n", "ok.toml");
  CHECK_FALSE(ode_only.ode.closed_form_rests);

  auto run = [](const KineticsScenario& sc) {
    kin::PopulationOptions o;
    o.closed_form_rests = sc.ode.closed_form_rests;
    o.closed_form_shear = sc.ode.closed_form_shear;
    o.rtol = sc.ode.rtol;
    o.atol = sc.ode.atol;
    kin::PopulationIntegrator integ(kin::derive_rates(sc.parameters), o);
    return integ.final_state(sc.schedule);
  };
  const auto a = run(exact);
  const auto b = run(ode_only);
  CHECK(a.x_f == Approx(b.x_f).margin(1e-9));
  CHECK(a.x_d == Approx(b.x_d).margin(1e-9));
  CHECK(a.x_h == Approx(b.x_h).margin(1e-12));
  CHECK_THROWS_AS(parse_kinetics_scenario(base + "[ode]\nclosed_form_shear = 1\n", "bad.toml"),
                  InputError);
}

TEST_CASE("scenario numerical domain: each key has a range, and values valid one by one but not together are refused") {
  // Each key's own range (docs/SCENARIO.md, numerical domain).
  check_message(error_for(with("kappa = 6.25e-5", "kappa = 1e300")), 9, "mortar.kappa",
                "expected a number in [0, 100]");
  check_message(error_for(with("eta_Pa_s = 0.001", "eta_Pa_s = 1e-300")), 8, "mortar.eta_Pa_s",
                "expected a viscosity in [1e-06, 1000] Pa·s");
  check_message(error_for(with("E_J_per_mol = 44977", "E_J_per_mol = 1e7")), 4, "mortar.E_J_per_mol",
                "expected an activation energy in (0, 200000] J/mol");
  check_message(error_for(with("dk_n_N_per_m = 3966", "dk_n_N_per_m = 1e300")), 12, "mortar.dk_n_N_per_m",
                "expected a stiffness in [0, 1e+12] N/m");
  check_message(error_for(with("duration_min = 5", "duration_min = 1e300")), 17, "schedule[1].duration_min",
                "expected a duration in [1.66667e-08, 166667] min");
  check_message(error_for(with("rotor_rpm = 10", "shear_rate_per_s = 1e60")), 21,
                "schedule[2].shear_rate_per_s", "expected a shear rate in [0, 1e+06] 1/s");
  check_message(error_for(custom + "[ode]\nrtol = 1e-300\n"), 23, "ode.rtol",
                "expected a relative tolerance in [1e-13, 1e-06]");
  check_message(error_for(custom + "[ode]\natol = 1e-10\n"), 23, "ode.atol",
                "expected an absolute tolerance in [1e-20, 1e-14]");
  check_message(error_for("t_start_s = 1e8\n" + custom), 1, "t_start_s",
                "expected a time after mixing in [0, 1e+07] s");
  // Together: the Brownian rate aN = 8 kT N/(3 eta), named at eta_Pa_s's line.
  check_message(error_for(with("N = 5e17", "N = 1e24")), 8, "mortar.eta_Pa_s",
                "the Brownian rate aN = 8 kT N/(3 eta) is 1.07");
  // the hydration rate beta = f(T)/t_i, named at t_i_min's line
  check_message(error_for(with("t_i_min = 360", "t_i_min = 0.01")), 5, "mortar.t_i_min",
                "the hydration rate beta (Eq 5) is 1.66667 1/s, above the verified 1 1/s");
  // the deflocculation rate c = kappa shear / cos: at the shear rate's line, with the largest
  // rate this mortar allows
  check_message(error_for(with("kappa = 6.25e-5", "kappa = 100")), 21, "schedule[2].rotor_rpm",
                "c = kappa * shear_rate / cos_theta_cm0 is at most 100 1/s");
  check_message(error_for(with("rotor_rpm = 10", "shear_rate_per_s = 1\nshear_rate_end_per_s = 2e6")), 22,
                "schedule[2].shear_rate_end_per_s", "expected a shear rate in [0, 1e+06] 1/s");
  check_message(error_for(with("rotor_rpm = 10", "shear_rate_per_s = 1\nshear_rate_end_per_s = 2e4",
                                with("kappa = 6.25e-5", "kappa = 0.01"))),
                22, "schedule[2].shear_rate_end_per_s",
                "20000 1/s gives c = 200 1/s with kappa/cos_theta_cm0 = 0.01; lower the shear rate "
                "(at most 10000 1/s for this mortar) or kappa");
  // the schedule's end, at the duration that crosses it
  check_message(error_for(with("duration_s = 30", "duration_s = 9.9999e6")), 20, "schedule[2].duration_s",
                "expected a schedule within 1e+07 s after mixing");
  // rows: estimated before any is made
  check_message(error_for(custom + "[output]\ninterval_s = 1e-6\n"), 23, "output.interval_s",
                "expected at most 1e+06 output rows (about 0.4 GB in memory and on disk); this scenario "
                "would make 3.3e+08 rows (about 132 GB); use interval_s >= 0.000330001 s");
  // at the limit: accepted
  const KineticsScenario ok = parse_kinetics_scenario(custom + "[output]\ninterval_s = 0.000331\n", "ok.toml");
  CHECK(thixodem::io::kinetics_output_times(ok).size() <= 1000000);
}

TEST_CASE("scenario: a directory given as the scenario says so and lists its TOML files") {
  const std::string dir = source_path("scenes/paper");
  try {
    read_kinetics_scenario(dir);
    FAIL("a directory was read as a scenario");
  } catch (const InputError& e) {
    const std::string what = e.what();
    CHECK(what.find(dir + ": is a directory, not a scenario file; give a TOML scenario file") == 0);
    CHECK(what.find("series1.toml") != std::string::npos);
    CHECK(what.find("mortar") == std::string::npos);
  }
}
