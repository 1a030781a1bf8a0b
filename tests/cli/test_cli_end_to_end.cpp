// End-to-end runs of the built `thixodem` executable (path from CMake: THIXODEM_EXE): exit
// statuses, no partial output on bad input, the stable JSON of `kinetics point`, --help and
// --version, `verify eq12`, the default scene. Expected physics values come from the audit.
#include <catch2/catch.hpp>

#include <H5Cpp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "io/hdf5_writer.hpp"
#include "io/scenario_kinetics.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"
#include "tests/support/cli_process.hpp"
#include "thixodem_version.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("thixodem_test_cli_e2e_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

using test_support::has;
using test_support::Run;
using test_support::slurp;

// Runs `thixodem ARGS` in `cwd`; stdout and stderr are captured through files outside cwd.
Run run_thixodem(const std::string& args, const fs::path& cwd) {
  return test_support::run_program(THIXODEM_EXE, args, cwd);
}

// CSV → columns by header name.
std::map<std::string, std::vector<double>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::size_t i = 0;
    for (std::string v; std::getline(ls, v, ','); ++i) cols[names.at(i)].push_back(std::stod(v));
  }
  return cols;
}

bool dir_has_no_outputs(const fs::path& dir) {
  if (!fs::exists(dir)) return true;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    return false;  // not even a temporary
  }
  return true;
}

}  // namespace

TEST_CASE("thixodem --help lists every subcommand and each subcommand lists its options") {
  const fs::path d = scratch("help");
  Run r = run_thixodem("--help", d);
  CHECK(r.status == 0);
  for (const char* s : {"kinetics", "verify", "bench"}) CHECK(has(r.out, s));
  r = run_thixodem("kinetics --help", d);
  CHECK(r.status == 0);
  for (const char* s : {"scenario", "--output-dir", "point"}) CHECK(has(r.out, s));
  r = run_thixodem("kinetics point --help", d);
  CHECK(r.status == 0);
  for (const char* s : {"--series", "--t0-min", "--tstar-s", "--shear-rate", "--T-C", "--units", "--json", "1/s", "min"})
    CHECK(has(r.out, s));
  r = run_thixodem("verify eq12 --help", d);
  CHECK(r.status == 0);
  CHECK(has(r.out, "--json"));
  r = run_thixodem("bench kinetics --help", d);
  CHECK(r.status == 0);
  for (const char* s : {"--output-dir", "--json", "--rtols"}) CHECK(has(r.out, s));
  fs::remove_all(d);
}

TEST_CASE("thixodem --version prints the version and the git hash") {
  const fs::path d = scratch("version");
  const Run r = run_thixodem("--version", d);
  CHECK(r.status == 0);
  CHECK(r.out == std::string("thixodem ") + thixodem::version + " (git " + thixodem::git_hash + ")\n");
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics with no scenario runs the default scene (audit D7 values)") {
  const fs::path d = scratch("default");
  const Run r = run_thixodem("kinetics -o res", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(has(r.out, "x_f"));
  CHECK(has(r.out, "k_nt [N/m]"));
  CHECK(has(r.out, "default.toml"));
  REQUIRE(fs::exists(d / "res" / "kinetics.h5"));
  const auto c = read_csv(d / "res" / "kinetics.csv");
  const auto& t = c.at("t_s");
  const auto& x_f = c.at("x_f");
  const auto& x_d = c.at("x_d");
  REQUIRE(t.size() == 20);  // start, every 30 s of the 5 min rest (10 rows), 9 level ends
  // Audit D7 (S1, SI, reflocculating): x_f 0.98549 after the rest, 0.97483 at the end of the
  // 10 rpm level (t = 450 s), 0.97181 at the end; x_d peaks at 4.33e-3.
  CHECK(t[10] == 300.0);
  CHECK(x_f[10] == Approx(0.98549).margin(1e-5));
  CHECK(t[15] == 450.0);
  CHECK(x_f[15] == Approx(0.97483).margin(1e-5));
  CHECK(x_f.back() == Approx(0.97181).margin(1e-5));
  CHECK(*std::max_element(x_d.begin() + 11, x_d.end()) == Approx(4.33e-3).margin(1e-5));  // under shear
  // conservation and Eq 15 (integer counts sum to N* = 5903)
  for (std::size_t i = 0; i < t.size(); ++i) {
    CHECK(c.at("x_h")[i] + x_d[i] + x_f[i] == Approx(1.0).margin(1e-12));
    CHECK(c.at("n_clumped")[i] + c.at("n_flocculated")[i] + c.at("n_dispersed")[i] == 5903.0);
  }
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics over macro-step segments equals a chain of advance calls bit for bit") {
  // A coupled kinetics <-> DEM run with the DEM replaced by a fixed shear-rate history: its macro
  // steps written as the segments of a scenario. The CSV keeps every digit (%.17g), so the rows at
  // the segment ends must be the chain's states exactly, rows inside the segments notwithstanding.
  namespace kin = thixodem::kinetics;
  const fs::path d = scratch("macro_steps");
  std::string text = "series = 1\nt_start_s = 0\n[output]\ninterval_s = 0.25\n";
  std::vector<std::pair<double, double>> steps;  // (duration s, shear rate 1/s)
  for (int i = 0; i < 30; ++i) steps.emplace_back(0.001, 0.0);  // the stiff start after mixing
  for (int i = 0; i < 10; ++i) steps.emplace_back(0.5, 10.0);
  for (int i = 0; i < 4; ++i) steps.emplace_back(60.0, 0.0);
  for (int i = 0; i < 6; ++i) steps.emplace_back(2.0, 1000.0);
  for (int i = 0; i < 3; ++i) steps.emplace_back(20.0, 0.105);
  for (const auto& [dt, g] : steps) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "[[schedule]]\nduration_s = %.17g\nshear_rate_per_s = %.17g\n", dt, g);
    text += buf;
  }
  std::ofstream(d / "macro.toml") << text;
  const Run r = run_thixodem("kinetics macro.toml -o res -q", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto c = read_csv(d / "res" / "kinetics.csv");

  const auto sc = thixodem::io::parse_kinetics_scenario(text, "macro.toml");
  kin::PopulationOptions o;  // the scenario's [ode] defaults, as `thixodem kinetics` maps them
  o.reflocculate = sc.ode.reflocculate;
  o.rtol = sc.ode.rtol;
  o.atol = sc.ode.atol;
  o.closed_form_rests = sc.ode.closed_form_rests;
  o.closed_form_shear = sc.ode.closed_form_shear;
  kin::PopulationIntegrator chain(kin::derive_rates(sc.parameters), o);
  kin::PopulationState s = kin::initial_population_state(kin::derive_rates(sc.parameters), 0.0);
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  std::size_t row = 0, matched = 0;
  for (const auto& [dt, g] : steps) {
    s = chain.advance(s, dt, g).state;
    while (row < c.at("t_s").size() && c.at("t_s")[row] < s.t_s) ++row;
    REQUIRE(row < c.at("t_s").size());
    CHECK(bits(c.at("t_s")[row]) == bits(s.t_s));
    CHECK(bits(c.at("x_h")[row]) == bits(s.x_h));
    CHECK(bits(c.at("x_d")[row]) == bits(s.x_d));
    CHECK(bits(c.at("x_f")[row]) == bits(s.x_f));
    ++matched;
  }
  CHECK(matched == steps.size());
  CHECK(c.at("t_s").size() > steps.size() + 100);  // rows inside the segments too
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics SCENARIO writes the scenario text and version into kinetics.h5") {
  const fs::path d = scratch("scene");
  const std::string scene = std::string(THIXODEM_SOURCE_DIR) + "/scenes/paper/series3.toml";
  const Run r = run_thixodem("kinetics '" + scene + "' -o res -q", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.out.empty());
  H5::H5File f((d / "res" / "kinetics.h5").string(), H5F_ACC_RDONLY);
  CHECK(thixodem::io::read_text(f, "scenario") == slurp(scene));
  CHECK(thixodem::io::read_string_attribute(f, "thixodem_version") == thixodem::version);
  CHECK(thixodem::io::read_string_attribute(f, "git_hash") == thixodem::git_hash);
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics: a scenario of more than 64 KiB runs to the end with its text and labels stored") {
  // HDF5 keeps attributes in the object header (one message < 64 KiB): a scenario text stored
  // as an attribute failed only when the results were written, after the whole integration
  const fs::path d = scratch("big");
  std::string text = "# a long protocol: 1200 alternating rest and shear levels\nseries = 1\nunits = \"si\"\n\n"
                     "[output]\ninterval_s = 600\nN_star = 5903\n\n[[schedule]]\nlabel = \"rest\"\nduration_min = 5\n";
  std::string labels = "rest";
  for (int k = 0; k < 1200; ++k) {
    const std::string label = "level " + std::to_string(k) + (k % 2 ? " (rest between two shearing levels)" : " at 2.5 rpm");
    text += "\n[[schedule]]\nlabel = \"" + label + "\"\nduration_s = 10\n" + (k % 2 ? "" : "rotor_rpm = 2.5\n");
    labels += "\n" + label;
  }
  REQUIRE(text.size() > 70000);
  REQUIRE(labels.size() > 36000);
  {
    std::ofstream(d / "big.toml") << text;
  }
  const Run r = run_thixodem("kinetics big.toml -o res -q", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  H5::H5File f((d / "res" / "kinetics.h5").string(), H5F_ACC_RDONLY);
  CHECK(thixodem::io::read_text(f, "scenario") == text);
  CHECK(thixodem::io::read_text(f.openGroup("/segments"), "labels") == labels);
  CHECK(thixodem::io::read_dataset(f.openGroup("/segments"), "t_end_s").size() == 1201);
  CHECK(fs::exists(d / "res" / "kinetics.csv"));
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics: bad input exits 2 and names file/line/key and writes nothing") {
  const fs::path d = scratch("bad");
  const std::string good = slurp(std::string(THIXODEM_SOURCE_DIR) + "/scenes/default.toml");
  struct Case {
    std::string from, to, message;
  };
  const std::vector<Case> cases{
      {"duration_min = 5", "duraton_min = 5", "(found 'duraton_min' on line 27: a typo?)"},
      {"rotor_rpm = 10", "rotor_rpm = 10\nrpm_end = 1", "unknown key in [[schedule]] entry 6"},
      {"units = \"si\"", "units = \"si\"\n[mortar]\nT_C = -3", "above freezing"},
      {"units = \"si\"", "units = \"si\"\n[mortar]\nN = 0", "key 'mortar.N'"},
      {"duration_s = 30", "duration_s = -30", "expected a duration in [1e-06, 1e+07] s"},
      {"rtol = 1e-8", "rtol = \"tight\"", "key 'ode.rtol'"},
  };
  for (const auto& c : cases) {
    INFO(c.to);
    std::string text = good;
    text.replace(text.find(c.from), c.from.size(), c.to);
    std::ofstream(d / "bad.toml") << text;
    const Run r = run_thixodem("kinetics bad.toml -o res", d);
    CHECK(r.status == 2);
    CHECK(has(r.err, "bad.toml:"));
    CHECK(has(r.err, c.message));
    CHECK(dir_has_no_outputs(d / "res"));
  }
  std::ofstream(d / "empty.toml") << "series = 1\nschedule = []\n";
  Run r = run_thixodem("kinetics empty.toml -o res", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "empty.toml:2: key 'schedule': expected at least one [[schedule]] entry"));
  CHECK(dir_has_no_outputs(d / "res"));
  r = run_thixodem("kinetics does-not-exist.toml -o res", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "does-not-exist.toml: cannot read the file"));
  CHECK(dir_has_no_outputs(d / "res"));
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics: values that pass a range check but would break the numerics exit 2 naming key and limit") {
  // Each example once ended in unbounded memory, bad_alloc, a nonsense result with exit 0, or a
  // raw CVODE message with exit 1. Now: exit 2, the key and its limit, no CVODE text, nothing
  // written.
  const fs::path d = scratch("domain");
  const std::string good = slurp(std::string(THIXODEM_SOURCE_DIR) + "/scenes/default.toml");
  struct Case {
    std::string from, to, message;
  };
  const std::vector<Case> cases{
      // memory without bound (a row every 30 s of 1e300 min)
      {"duration_min = 5", "duration_min = 1e300",
       "default.toml:27: key 'schedule[1].duration_min': expected a duration in [1.66667e-08, 166667] min"},
      // bad_alloc (rows every 1e-6 s)
      {"interval_s = 30", "interval_s = 1e-6",
       "key 'output.interval_s': expected at most 1e+06 output rows (about 0.4 GB in memory and on disk); "
       "this scenario would make 5.7e+08 rows"},
      // x_h = 1 for the rest of the run with "0 negative clamps"
      {"rotor_rpm = 10", "shear_rate_per_s = 1e60",
       "key 'schedule[6].shear_rate_per_s': expected a shear rate in [0, 1e+06] 1/s"},
      // CV_RHSFUNC_FAIL, CV_ILL_INPUT
      {"units = \"si\"", "units = \"si\"\n[mortar]\nkappa = 1e300", "key 'mortar.kappa': expected a number in [0, 100]"},
      {"units = \"si\"", "units = \"si\"\n[mortar]\neta_Pa_s = 1e-300",
       "key 'mortar.eta_Pa_s': expected a viscosity in [1e-06, 1000] Pa·s"},
      // each value in range, together out of the domain
      {"units = \"si\"", "units = \"si\"\n[mortar]\nkappa = 50",
       "key 'schedule[6].rotor_rpm': expected a shear rate whose deflocculation rate c"},
      {"units = \"si\"", "units = \"si\"\n[mortar]\nN = 1e25\neta_Pa_s = 1e-3",
       "key 'mortar.eta_Pa_s': expected values whose rates are in the verified numerical domain"},
      {"rtol = 1e-8", "rtol = 1e-300", "key 'ode.rtol': expected a relative tolerance in [1e-13, 1e-06]"},
  };
  for (const auto& c : cases) {
    INFO(c.to);
    std::string text = good;
    text.replace(text.find(c.from), c.from.size(), c.to);
    std::ofstream(d / "default.toml") << text;
    const Run r = run_thixodem("kinetics default.toml -o res", d);
    CHECK(r.status == 2);
    CHECK(has(r.err, c.message));
    CHECK_FALSE(has(r.err, "CVODE"));
    CHECK(dir_has_no_outputs(d / "res"));
  }
  // kinetics point: CVODE errors with exit 0 (--shear-rate 1e300), CV_CONV_FAILURE (--t0-min 1e300)
  Run r = run_thixodem("kinetics point --series 1 --t0-min 10 --tstar-s 60 --shear-rate 1e300", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key '--shear-rate': expected a shear rate in [0, 1e+06] 1/s"));
  CHECK_FALSE(has(r.err, "CVODE"));
  CHECK(r.out.empty());
  r = run_thixodem("kinetics point --series 1 --t0-min 1e300 --tstar-s 60 --shear-rate 10", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key '--t0-min': expected a rest time in [0, 166667] min"));
  r = run_thixodem("kinetics point --series 1 --t0-min 10 --tstar-s 1e7 --shear-rate 10", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key '--tstar-s': expected a shearing time >= 0 s that ends within 1e+07 s"));
  // at the limits: a physical answer
  r = run_thixodem("kinetics point --series 1 --t0-min 10 --tstar-s 60 --shear-rate 1e6 --json", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["ode_refloc"].get<double>() > 0.0);   // quasi-steady flocs, not all "hydrated"
  CHECK(j["ode_refloc_x_h"].get<double>() == Approx(j["x_h"].get<double>() + 60.0 * j["beta_per_s"].get<double>()));
  CHECK(j["ode_refloc_x_d"].get<double>() > 0.85);  // most flocs dispersed: x_f = aN x_d^2 / c
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics: a directory as the scenario and an empty -o say what is wrong and what to do") {
  const fs::path d = scratch("dir_and_o");
  fs::create_directories(d / "scenes");
  std::ofstream(d / "scenes" / "a.toml") << "series = 1\n[[schedule]]\nduration_s = 1\n";
  Run r = run_thixodem("kinetics scenes -o res", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "scenes: is a directory, not a scenario file; give a TOML scenario file"));
  CHECK(has(r.err, "this directory holds a.toml"));
  CHECK_FALSE(has(r.err, "mortar"));
  CHECK(dir_has_no_outputs(d / "res"));
  r = run_thixodem("kinetics scenes/a.toml -o ''", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key '--output-dir': expected a directory name, got an empty string; leave -o out"));
  CHECK_FALSE(fs::exists(d / "out"));
  r = run_thixodem("bench kinetics -o '' --rtols 1e-8 --min-seconds 0 --no-gsl", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key '--output-dir': expected a directory name, got an empty string"));
  r = run_thixodem("kinetics scenes/a.toml -q", d);  // -o left out: the default, as documented
  CHECK(r.status == 0);
  CHECK(fs::exists(d / "out" / "a" / "kinetics.csv"));
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics point --json: one object with the stable keys (audit A4/P8 values)") {
  const fs::path d = scratch("point");
  const Run r = run_thixodem("kinetics point --series 1 --t0-min 10 --tstar-s 300 --shear-rate 10 --json", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);  // throws (fails) unless it is exactly one object
  REQUIRE(j.is_object());
  for (const char* k : {"x_h", "x_d", "x_f", "eq12_exact", "eq12_printed", "eq10", "ode_refloc",
                        "ode_norefloc", "k_nt", "k_st"}) {
    INFO(k);
    REQUIRE(j.contains(k));
    CHECK(j[k].is_number());
  }
  REQUIRE(j.contains("clamped"));
  CHECK(j["clamped"].is_boolean());
  // Audit P1 (rest at 10 min), A4 (after 300 s at 10 1/s), P8 (ODE), B4 (k from exact Eq 12)
  CHECK(j["x_h"].get<double>() == Approx(0.0277777778).epsilon(1e-9));
  CHECK(j["x_d"].get<double>() == Approx(3.0874698e-4).epsilon(1e-7));
  CHECK(j["x_f"].get<double>() == Approx(0.97191347524).epsilon(1e-9));
  CHECK(j["eq12_exact"].get<double>() == Approx(0.79097).margin(1e-5));
  CHECK(j["eq12_printed"].get<double>() == Approx(0.7842).margin(1e-4));
  CHECK(j["eq10"].get<double>() == Approx(0.8057).margin(1e-4));
  CHECK(j["ode_refloc"].get<double>() == Approx(0.947853656).epsilon(1e-7));
  CHECK(j["ode_norefloc"].get<double>() == Approx(0.7932).margin(1e-4));
  CHECK(j["k_nt"].get<double>() == Approx(4137.0).margin(0.1));
  CHECK(j["k_st"].get<double>() == Approx(1432.2).margin(0.1));
  CHECK_FALSE(j["clamped"].get<bool>());
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics point: clamping at t0 = 0 is reported (audit P9)") {
  const fs::path d = scratch("clamp");
  const Run r = run_thixodem("kinetics point --series 1 --t0-min 0 --tstar-s 10 --shear-rate 10 --json", d);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["clamped"].get<bool>());
  CHECK(j["eq12_exact"].get<double>() == 0.0);
  CHECK(j["eq12_exact_raw"].get<double>() == Approx(-0.0057845).margin(1e-6));
  CHECK(j["k_nt"].get<double>() == 1000.0);
  CHECK(j["k_st"].get<double>() == 400.0);
  // without --json: a readable table with the same numbers
  const Run t = run_thixodem("kinetics point --series 1 --t0-min 0 --tstar-s 10 --shear-rate 10", d);
  CHECK(t.status == 0);
  CHECK(has(t.out, "Eq 12 exact"));
  CHECK(has(t.out, "[clamped"));
  fs::remove_all(d);
}

TEST_CASE("thixodem kinetics point: bad options exit 2 with the option named") {
  const fs::path d = scratch("pointbad");
  Run r = run_thixodem("kinetics point --series 4 --t0-min 1 --tstar-s 1 --shear-rate 1", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "--series"));
  r = run_thixodem("kinetics point --series 1 --t0-min 1 --tstar-s 1 --shear-rate 1 --T-C -5", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key '--T-C': expected a temperature above freezing"));
  r = run_thixodem("kinetics point --series 1 --t0-min -2 --tstar-s 1 --shear-rate 1", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "--t0-min"));
  r = run_thixodem("kinetics point --t0-min 1 --tstar-s 1 --shear-rate 1", d);  // --series missing
  CHECK(r.status == 2);
  r = run_thixodem("kinetics point --series 1 --t0-min 1 --tstar-s 1 --shear-rate 1 --units SI", d);
  CHECK(r.status == 2);
  fs::remove_all(d);
}

TEST_CASE("thixodem verify eq12 exits 0 and its JSON says pass") {
  const fs::path d = scratch("verify");
  Run r = run_thixodem("verify eq12", d);
  INFO(r.out << r.err);
  CHECK(r.status == 0);
  CHECK(has(r.out, "result: PASS"));
  CHECK(has(r.out, "errata"));
  r = run_thixodem("verify eq12 --json", d);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["pass"].get<bool>());
  CHECK(j["readings"].size() == 2);
  fs::remove_all(d);
}

TEST_CASE("thixodem bench kinetics with one rtol and no repeats writes work_precision.csv") {
  const fs::path d = scratch("bench");
  const Run r = run_thixodem("bench kinetics --rtols 1e-8 --min-seconds 0 --no-gsl -o wp", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const std::string csv = slurp(d / "wp" / "work_precision.csv");
  CHECK(csv.rfind("method,rtol,atol,max_error,error_vs_exact_rest,us_per_prediction,", 0) == 0);
  CHECK(has(csv, "\"cvode-bdf\",1e-08,"));
  CHECK(has(r.out, "speed target"));
  fs::remove_all(d);
}
