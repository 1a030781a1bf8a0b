// The calibration: scene-text edits (and the marked calibrated scene), the calibration file's
// errors, the optimiser loop on an objective whose minimum is known, the evaluation cache
// (a stopped calibration resumes without repeating a run) and a kinetics calibration that
// recovers a Table 2 value from targets computed by the kinetics library directly.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "driver/calibration.hpp"
#include "driver/evaluation.hpp"
#include "io/calibration_scene.hpp"
#include "io/input_error.hpp"
#include "io/scenario_kinetics.hpp"
#include "io/toml_reader.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"
#include "tests/support/cli_process.hpp"

namespace fs = std::filesystem;
using namespace thixodem;
using test_support::has;
using test_support::slurp;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("thixodem-calibration-test-" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

// The analytic evaluator: a scene `a = .., b = ..` gives f1 = a + b and f2 = a - 2 b, so the
// targets f1 = 4, f2 = 1 are met at exactly a = 3, b = 1 (solved by hand). A `seed` adds the
// "noise" 0.1 (seed - 1.5) to f1, which the mean over seeds 1 and 2 cancels. Counts its runs.
std::atomic<int> analytic_runs{0};
void register_analytic_evaluator() {
  driver::Evaluator e;
  e.name = "test-analytic";
  e.description = "f1 = a + b, f2 = a - 2b";
  e.observables = {"f1", "f2"};
  e.check = [](const driver::EvaluationInput& in) {
    io::TableReader r = io::TomlDocument::from_string(in.scene_text, in.source_name).root();
    r.number("a", io::NumberRange::closed(-10, 10));
    r.number("b", io::NumberRange::closed(-10, 10));
    r.optional_integer("seed", io::NumberRange::closed(1, 2));
    r.finish();
  };
  e.run = [](const driver::EvaluationInput& in) {
    ++analytic_runs;
    io::TableReader r = io::TomlDocument::from_string(in.scene_text, in.source_name).root();
    const double a = r.number("a"), b = r.number("b");
    const auto seed = r.optional_integer("seed");
    const double noise = seed ? 0.1 * (static_cast<double>(*seed) - 1.5) : 0.0;
    return driver::Observables{{"f1", a + b + noise}, {"f2", a - 2 * b}};
  };
  driver::evaluator_registry().add(e);
}

std::string analytic_calibration(int max_evaluations, bool stop_within) {
  return "base_scene = \"scene.toml\"\nevaluator = \"test-analytic\"\n"
         "[[free]]\nkey = \"a\"\nmode = \"absolute\"\nlower = -5\nupper = 5\nstart = 0\n"
         "[[free]]\nkey = \"b\"\nmode = \"absolute\"\nlower = -5\nupper = 5\nstart = 0\n"
         "[[target]]\nobservable = \"f1\"\nvalue = 4\ntolerance = 1e-4\nsource = \"by hand\"\n"
         "[[target]]\nobservable = \"f2\"\nvalue = 1\ntolerance = 1e-4\nsource = \"by hand\"\n"
         "[optimiser]\nmax_evaluations = " + std::to_string(max_evaluations) +
         "\nxtol_rel = 1e-9\nstop_within_tolerance = " + (stop_within ? "true" : "false") + "\n";
}

io::CalibrationSpec analytic_spec(const fs::path& dir, int max_evaluations, bool stop_within = true) {
  write(dir / "scene.toml", "# the analytic scene\na = 0.5   # first\nb = -0.5  # second\n");
  write(dir / "calibration.toml", analytic_calibration(max_evaluations, stop_within));
  return io::read_calibration(dir / "calibration.toml");
}

std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

}  // namespace

TEST_CASE("scene paths: keys and 1-based array indices; malformed paths are refused") {
  const io::ScenePath p = io::parse_scene_path("schedule[2].duration_s");
  REQUIRE(p.parts.size() == 3);
  CHECK(p.parts[0].key == "schedule");
  CHECK(p.parts[1].key.empty());
  CHECK(p.parts[1].index == 1);
  CHECK(p.parts[2].key == "duration_s");
  for (const char* bad : {"", "a..b", "a.", "a[0]", "a[x]", "a[1", ".a", "a b"})
    CHECK_THROWS_AS(io::parse_scene_path(bad), std::invalid_argument);
}

TEST_CASE("edit_scene_text: values set by path, doubles read back exactly, missing tables created") {
  const std::string text = "x = 1\n[contact.particle]\nk_n = 1200 # c\n[[schedule]]\nd = 30\n[[schedule]]\nd = 40\n";
  const double v = 0.1 + 0.2;  // not a short decimal
  const std::string edited = io::edit_scene_text(
      text, {io::number_edit("contact.particle.k_n", v), io::number_edit("schedule[2].d", 41.5),
             io::number_edit("new.table.key", 7)});
  const toml::table t = toml::parse(edited);
  CHECK(t["contact"]["particle"]["k_n"].value<double>() == v);
  CHECK(t["schedule"][1]["d"].value<double>() == 41.5);
  CHECK(t["schedule"][0]["d"].value<std::int64_t>() == 30);
  CHECK(t["new"]["table"]["key"].value<double>() == 7.0);
  CHECK(t["x"].value<std::int64_t>() == 1);
  CHECK_THROWS_AS(io::edit_scene_text(text, {io::number_edit("schedule[3].d", 1)}), std::invalid_argument);
}

TEST_CASE("mark_scene_values: only the changed lines change, each marked with its old value and keeping its comment") {
  const std::string original =
      "# a scene\n"
      "series = 1   # Tables 2-4\n"
      "\n"
      "[contact.particle]          # Table 3\n"
      "k_n_N_per_m = 1200          # Table 3 (N/m)\n"
      "friction = 0.2\n"
      "inline = { a = 1, b = 2 }   # two on a line\n"
      "\n"
      "[sample]\n"
      "particles = 5903\n";
  const std::string marked = io::mark_scene_values(
      original,
      {{"contact.particle.k_n_N_per_m", 1534.25}, {"contact.particle.friction", 0.31},
       {"contact.particle.inline.b", 2.5}, {"contact.particle.C_n", 0.35}, {"beaker.inner_diameter_mm", 90},
       {"T_C", 21}},
      "calibrated (test)");
  const auto got = lines_of(marked);
  const auto orig = lines_of(original);
  // every original line is kept, in order; three are rewritten in place; the added keys are
  // the lines marked "not set before" and the appended [beaker] table
  std::vector<std::string> kept;
  for (const std::string& l : got)
    if (!has(l, "not set before")) kept.push_back(l);
  REQUIRE(kept.size() == orig.size() + 2);
  CHECK(kept[kept.size() - 2].empty());
  CHECK(kept.back() == "[beaker]");
  int changed = 0;
  for (std::size_t i = 0; i < orig.size(); ++i)
    if (kept[i] != orig[i]) {
      ++changed;
      CHECK(has(kept[i], "# calibrated (test): was "));
    }
  CHECK(changed == 3);
  CHECK(has(marked, "k_n_N_per_m = 1534.25  # calibrated (test): was 1200; Table 3 (N/m)\n"));
  CHECK(has(marked, "friction = 0.31  # calibrated (test): was 0.2\n"));
  CHECK(has(marked, "inline = { a = 1, b = 2.5 }  # calibrated (test): was 2; two on a line\n"));
  CHECK(has(marked, "[contact.particle]          # Table 3\nC_n = 0.35  # calibrated (test): not set before\n"));
  CHECK(has(marked, "\n[beaker]\ninner_diameter_mm = 90.0  # calibrated (test): not set before\n"));
  CHECK(has(marked, "# a scene\nT_C = 21.0  # calibrated (test): not set before\nseries = 1   # Tables 2-4\n"));
  const toml::table t = toml::parse(marked);
  CHECK(t["contact"]["particle"]["k_n_N_per_m"].value<double>() == 1534.25);
  CHECK(t["sample"]["particles"].value<std::int64_t>() == 5903);
  // what cannot be edited on its line is refused, not written wrong
  CHECK(io::mark_scene_values("v = [\n 1,\n 2\n]\n", {{"v[2]", 3}}, "x") == "v = [\n 1,\n 3.0  # x: was 2\n]\n");
  CHECK_THROWS_AS(io::mark_scene_values("name = \"x\"\n", {{"name", 3}}, "x"), std::invalid_argument);
}

TEST_CASE("calibration file: each bad input is an InputError naming file, line and key") {
  const fs::path d = scratch("bad-input");
  write(d / "scene.toml", "a = 0.5\nb = -0.5\n");
  const std::string head = "base_scene = \"scene.toml\"\nevaluator = \"test-analytic\"\n";
  const std::string free_a = "[[free]]\nkey = \"a\"\nmode = \"absolute\"\nlower = -1\nupper = 1\nstart = 0\n";
  const std::string target = "[[target]]\nobservable = \"f1\"\nvalue = 1\ntolerance = 0.1\nsource = \"x\"\n";
  register_analytic_evaluator();
  auto error = [&](const std::string& text) {
    write(d / "c.toml", text);
    return input_error_of([&] {
      const auto spec = io::read_calibration(d / "c.toml");
      driver::check_calibration(spec, 0);
    });
  };
  CHECK_THAT(error(head + "[[free]]\nkey = \"a\"\nmode = \"absolute\"\nlower = 1\nupper = 1\nstart = 1\n" + target), Catch::Contains("c.toml:7: key 'free[1].upper'"));
  CHECK_THAT(error(head + "[[free]]\nkey = \"a\"\nmode = \"absolute\"\nlower = 0\nupper = 1\nstart = 2\n" + target), Catch::Contains("c.toml:8: key 'free[1].start'"));
  CHECK_THAT(error(head + "[[free]]\nkey = \"c\"\nmode = \"scale\"\nlower = 0.5\nupper = 2\nstart = 1\n" + target), Catch::Contains("c.toml:5: key 'free[1].mode'"));
  CHECK_THAT(error(head + free_a + "[[target]]\nobservable = \"f9\"\nvalue = 1\ntolerance = 0.1\nsource = \"x\"\n"), Catch::Contains("c.toml:10: key 'target[1].observable'"));
  CHECK_THAT(error(head + free_a + "[[target]]\ncondition = \"hot\"\nobservable = \"f1\"\nvalue = 1\ntolerance = 0.1\nsource = \"x\"\n"), Catch::Contains("c.toml:10: key 'target[1].condition'"));
  CHECK_THAT(error(head + free_a + target + "[optimiser]\nmethd = \"bobyqa\"\n"), Catch::Contains("c.toml:15: key 'optimiser.methd'"));
  CHECK_THAT(error("base_scene = \"scene.toml\"\nevaluator = \"nope\"\n" + free_a + target), Catch::Contains("c.toml:2: key 'evaluator'"));
  CHECK_THAT(error("base_scene = \"missing.toml\"\nevaluator = \"test-analytic\"\n" + free_a + target), Catch::Contains("c.toml:1: key 'base_scene'"));
  // repeats with a seed the scene's reader refuses (it takes seeds 1 and 2)
  CHECK_THAT(error(head + free_a + target + "[repeats]\ncount = 3\n"), Catch::Contains("c.toml:14: key 'repeats.seed_key'"));
  // a bound the scene's own reader refuses (the analytic reader takes a, b in [-10, 10])
  CHECK_THAT(error(head + "[[free]]\nkey = \"a\"\nmode = \"absolute\"\nlower = -20\nupper = 1\nstart = 0\n" + target), Catch::Contains("c.toml:6: key 'free[1].lower'"));
}

TEST_CASE("calibration loop: finds the known minimum of an analytic objective, every point recorded") {
  register_analytic_evaluator();
  const fs::path d = scratch("analytic");
  const io::CalibrationSpec spec = analytic_spec(d, 200);
  auto pool = driver::make_serial_pool(driver::run_evaluation_job);
  driver::CalibrationOptions o;
  const driver::CalibrationResult r = driver::run_calibration(spec, *pool, o);
  const auto& best = r.points[r.best];
  CHECK(best.within_tolerance());
  CHECK(r.stop_reason == "every target within its tolerance");
  CHECK(best.values[0] == Approx(3.0).margin(1e-3));
  CHECK(best.values[1] == Approx(1.0).margin(1e-3));
  CHECK(r.points.size() < 200);
  CHECK(r.executed == r.points.size());  // no cache: every point ran
  const std::string csv = driver::evaluations_csv(spec, r);
  CHECK(lines_of(csv).size() == r.points.size() + 1);
  CHECK(lines_of(csv)[0] == "evaluation,a,b,base:f1,base:f1:residual,base:f2,base:f2:residual,objective");
  // the calibrated scene: the original lines with the values replaced and marked
  const std::string scene = driver::calibrated_scene_text(spec, r, "calibrated (test)");
  CHECK(has(scene, "# the analytic scene\na = "));
  CHECK(has(scene, "  # calibrated (test): was 0.5; first\nb = "));
  CHECK(has(scene, "  # calibrated (test): was -0.5; second\n"));
}

TEST_CASE("calibration: a free value with `also` sets every named key to the same value") {
  register_analytic_evaluator();
  const fs::path d = scratch("also");
  write(d / "scene.toml", "a = 0.5   # first\nb = -0.5  # second\n");
  // f1 = a + b = 2 a when b follows a: the target f1 = 4 is met at a = b = 2 exactly
  write(d / "calibration.toml",
        "base_scene = \"scene.toml\"\nevaluator = \"test-analytic\"\n"
        "[[free]]\nkey = \"a\"\nalso = [\"b\"]\nmode = \"absolute\"\nlower = -5\nupper = 5\nstart = 0\n"
        "[[target]]\nobservable = \"f1\"\nvalue = 4\ntolerance = 1e-4\nsource = \"by hand\"\n"
        "[optimiser]\nmax_evaluations = 100\nxtol_rel = 1e-9\n");
  const io::CalibrationSpec spec = io::read_calibration(d / "calibration.toml");
  REQUIRE(spec.free.size() == 1);
  CHECK(io::free_keys(spec.free[0]) == std::vector<std::string>{"a", "b"});
  const std::vector<io::SceneEdit> edits = io::run_edits(spec, {1.25}, 0, 0);
  const std::string edited = io::edit_scene_text(spec.base_scene_text, edits);
  CHECK(has(edited, "a = 1.25"));
  CHECK(has(edited, "b = 1.25"));
  auto pool = driver::make_serial_pool(driver::run_evaluation_job);
  const driver::CalibrationResult r = driver::run_calibration(spec, *pool, driver::CalibrationOptions{});
  const auto& best = r.points[r.best];
  CHECK(best.within_tolerance());
  CHECK(best.values[0] == Approx(2.0).margin(1e-3));
  const std::string scene = driver::calibrated_scene_text(spec, r, "calibrated (test)");
  CHECK(has(scene, "  # calibrated (test): was 0.5; first\nb = "));
  CHECK(has(scene, "  # calibrated (test): was -0.5; second\n"));
  const auto json = nlohmann::json::parse(driver::calibration_json(spec, r));
  CHECK(json["free"][0]["also"] == nlohmann::json::array({"b"}));

  // its errors: scale mode, a key named twice, a key another free value already sets, not a number
  const std::string head = "base_scene = \"scene.toml\"\nevaluator = \"test-analytic\"\n";
  const std::string target = "[[target]]\nobservable = \"f1\"\nvalue = 1\ntolerance = 0.1\nsource = \"x\"\n";
  auto error = [&](const std::string& text) {
    write(d / "c.toml", text);
    return input_error_of([&] { io::read_calibration(d / "c.toml"); });
  };
  CHECK_THAT(error(head + "[[free]]\nkey = \"a\"\nalso = [\"b\"]\nmode = \"scale\"\nlower = 0.5\nupper = 2\nstart = 1\n" + target),
             Catch::Contains("c.toml:5: key 'free[1].also'") && Catch::Contains("absolute"));
  CHECK_THAT(error(head + "[[free]]\nkey = \"a\"\nalso = [\"a\"]\nmode = \"absolute\"\nlower = -1\nupper = 1\nstart = 0\n" + target),
             Catch::Contains("c.toml:5: key 'free[1].also'") && Catch::Contains("twice"));
  CHECK_THAT(error(head + "[[free]]\nkey = \"b\"\nmode = \"absolute\"\nlower = -1\nupper = 1\nstart = 0\n"
                   "[[free]]\nkey = \"a\"\nalso = [\"b\"]\nmode = \"absolute\"\nlower = -1\nupper = 1\nstart = 0\n" + target),
             Catch::Contains("c.toml:11: key 'free[2].also'") && Catch::Contains("already free (line 3)"));
  CHECK_THAT(error(head + "[[free]]\nkey = \"a\"\nalso = [3]\nmode = \"absolute\"\nlower = -1\nupper = 1\nstart = 0\n" + target),
             Catch::Contains("c.toml:5: key 'free[1].also'") && Catch::Contains("strings"));
  CHECK_THAT(error(head + "[[free]]\nkey = \"a\"\nalso = []\nmode = \"absolute\"\nlower = -1\nupper = 1\nstart = 0\n" + target),
             Catch::Contains("c.toml:5: key 'free[1].also'") && Catch::Contains("non-empty"));
}

TEST_CASE("calibration loop: repeats with other seeds are averaged, one batch of runs per point") {
  register_analytic_evaluator();
  const fs::path d = scratch("repeats");
  write(d / "scene.toml", "a = 0.5\nb = -0.5\nseed = 1\n");
  write(d / "calibration.toml", analytic_calibration(200, true) + "[repeats]\ncount = 2\n");
  const auto spec = io::read_calibration(d / "calibration.toml");
  auto pool = driver::make_serial_pool(driver::run_evaluation_job);
  const auto r = driver::run_calibration(spec, *pool, {});
  const auto& best = r.points[r.best];
  CHECK(best.within_tolerance());
  CHECK(best.values[0] == Approx(3.0).margin(1e-3));
  CHECK(best.values[1] == Approx(1.0).margin(1e-3));
  REQUIRE(best.runs.size() == 2);  // seeds 1 and 2: f1 differs by the noise, the mean is a + b
  CHECK(best.runs[1].at("f1") - best.runs[0].at("f1") == Approx(0.1));
  CHECK(best.simulated[0] == Approx((best.runs[0].at("f1") + best.runs[1].at("f1")) / 2));
  CHECK(r.executed == 2 * r.points.size());
}

TEST_CASE("evaluation cache: a stopped calibration resumes and runs only what it had not finished") {
  register_analytic_evaluator();
  // the reference: the whole calibration, fresh
  const fs::path ref = scratch("cache-reference");
  auto pool = driver::make_serial_pool(driver::run_evaluation_job);
  driver::CalibrationOptions o;
  o.cache_dir = ref / "evaluations";
  const auto full = driver::run_calibration(analytic_spec(ref, 30, false), *pool, o);
  const std::size_t n = full.points.size();
  REQUIRE(n > 10);
  // a run stopped after 7 points (as a killed one would have left its cache) ...
  const fs::path d = scratch("cache-resume");
  o.cache_dir = d / "evaluations";
  analytic_runs = 0;
  const auto first = driver::run_calibration(analytic_spec(d, 7, false), *pool, o);
  CHECK(first.points.size() == 7);
  CHECK(analytic_runs == 7);
  // ... then resumed in the same directory: the 7 finished runs come from the cache
  analytic_runs = 0;
  const auto spec = analytic_spec(d, 30, false);
  const auto resumed = driver::run_calibration(spec, *pool, o);
  CHECK(resumed.from_cache == 7);
  CHECK(resumed.executed == n - 7);
  CHECK(analytic_runs == static_cast<int>(n - 7));
  CHECK(driver::evaluations_csv(spec, resumed) == driver::evaluations_csv(spec, full));
  // and once more: nothing runs at all
  analytic_runs = 0;
  const auto again = driver::run_calibration(spec, *pool, o);
  CHECK(analytic_runs == 0);
  CHECK(again.from_cache == n);
  // a damaged cache file is a miss, run again, never a wrong number
  std::size_t damaged = 0;
  for (const auto& e : fs::directory_iterator(d / "evaluations")) {
    write(e.path(), "{ not json");
    if (++damaged == 3) break;
  }
  analytic_runs = 0;
  const auto repaired = driver::run_calibration(spec, *pool, o);
  CHECK(analytic_runs == 3);
  CHECK(driver::evaluations_csv(spec, repaired) == driver::evaluations_csv(spec, full));
}

TEST_CASE("kinetics calibration: recovers the Table 2 water viscosity from x_f computed by the kinetics library") {
  const fs::path d = scratch("kinetics");
  const fs::path base = fs::path(THIXODEM_SOURCE_DIR) / "scenes" / "paper" / "series1.toml";
  // the targets, independently of the calibration: the population ODE of series 1 over a
  // 10-min rest, straight from the kinetics library
  io::KineticsScenario sc = io::read_kinetics_scenario(base);
  kinetics::Schedule rest;
  kinetics::Segment seg;
  seg.label = "rest";
  seg.duration_s = 600.0;
  rest.segments.push_back(seg);
  kinetics::PopulationIntegrator integ(kinetics::derive_rates(sc.parameters), io::population_options(sc.ode));
  const double x_f10 = integ.run(rest).final_state().x_f;
  REQUIRE(x_f10 > 0.5);
  REQUIRE(x_f10 < 1.0);
  char target[64];
  std::snprintf(target, sizeof target, "%.17g", x_f10);
  write(d / "c.toml", "base_scene = \"" + base.string() + "\"\nevaluator = \"kinetics\"\n"
                      "[[free]]\nkey = \"mortar.eta_Pa_s\"\nmode = \"scale\"\nlower = 0.3\nupper = 3\nstart = 2\n"
                      "[[condition]]\nname = \"rest 10 min\"\nset = { schedule = [ { label = \"rest\", duration_min = 10 } ] }\n"
                      "[[target]]\ncondition = \"rest 10 min\"\nobservable = \"x_f\"\nvalue = " + std::string(target) +
                      "\ntolerance = 1e-7\nsource = \"the kinetics library at Table 2\"\n"
                      "[optimiser]\nmax_evaluations = 60\nxtol_rel = 1e-10\n");
  const auto spec = io::read_calibration(d / "c.toml");
  auto pool = driver::make_serial_pool(driver::run_evaluation_job);
  const auto r = driver::run_calibration(spec, *pool, {});
  const auto& best = r.points[r.best];
  CHECK(best.within_tolerance());
  CHECK(best.p[0] == Approx(1.0).epsilon(1e-3));
  CHECK(best.values[0] == Approx(0.001).epsilon(1e-3));
}

TEST_CASE("dem calibration: recovers a sphere's density from the kinetic energy of its free fall") {
  // One sphere (r = 2 mm) falls from rest for 1000 steps of 1e-4 s: v = g t = 0.981 m/s
  // exactly for any consistent integrator, so its kinetic energy is ½ m (g t)² with
  // m = ρ 4/3 π r³; the target is that energy at ρ = 2000 kg/m³, computed here by hand.
  const fs::path d = scratch("dem");
  write(d / "fall.toml", "name = \"fall\"\ndt_s = 1e-4\nsteps = 1000\nthreads = 1\ngravity_m_per_s2 = [0.0, 0.0, -9.81]\n"
                         "domain_min_mm = [-50.0, -50.0, 900.0]\ndomain_max_mm = [50.0, 50.0, 1010.0]\n"
                         "[contact.particle]\nk_n_N_per_m = 1000\nk_s_N_per_m = 100\nfriction = 0.2\n"
                         "[[sphere]]\nx_mm = [0.0, 0.0, 1000.0]\nr_mm = 2.0\ndensity_kg_per_m3 = 1000  # a guess\n");
  const double pi = 3.14159265358979323846;
  const double m = 2000.0 * 4.0 / 3.0 * pi * std::pow(2e-3, 3);
  const double v = 9.81 * 0.1;
  char target[64];
  std::snprintf(target, sizeof target, "%.17g", 0.5 * m * v * v);
  write(d / "c.toml", "base_scene = \"fall.toml\"\nevaluator = \"dem\"\n"
                      "[[free]]\nkey = \"sphere[1].density_kg_per_m3\"\nmode = \"absolute\"\nlower = 500\nupper = 4000\nstart = 1000\n"
                      "[[target]]\nobservable = \"kinetic_J\"\nvalue = " + std::string(target) +
                      "\ntolerance = 1e-12\nsource = \"by hand: ½ m (g t)²\"\n[optimiser]\nmax_evaluations = 40\nxtol_rel = 1e-12\n");
  const auto spec = io::read_calibration(d / "c.toml");
  auto pool = driver::make_serial_pool(driver::run_evaluation_job);
  const auto r = driver::run_calibration(spec, *pool, {});
  const auto& best = r.points[r.best];
  CHECK(best.within_tolerance());
  CHECK(best.values[0] == Approx(2000.0).epsilon(1e-6));
  CHECK(best.runs[0].at("t_end_s") == Approx(0.1).epsilon(1e-12));
  // the calibrated scene: the [[sphere]] line replaced, its comment kept
  const std::string scene = driver::calibrated_scene_text(spec, r, "calibrated (test)");
  CHECK(has(scene, "  # calibrated (test): was 1000; a guess\n"));
}

TEST_CASE("calibration: a run refused for its input is reported at its file and key, not as a failed evaluation") {
  // the flow_table evaluator runs one test time per run: the small scene lists two
  std::ifstream in(std::string(THIXODEM_SOURCE_DIR) + "/scenes/examples/small-flowtable.toml");
  std::stringstream text;
  text << in.rdbuf();
  driver::EvaluationJob job;
  job.evaluator = "flow_table";
  job.input = {text.str(), "small-flowtable.toml", 1};
  const auto pool = driver::make_evaluation_pool();
  try {
    driver::run_evaluations(*pool, {job}, {});
    FAIL("a flow-table run of two test times was accepted");
  } catch (const io::InputError& e) {
    CHECK(e.file() == "small-flowtable.toml");
    CHECK(e.key() == "rest_min");
    CHECK(std::string(e.what()).find("one test time per run") != std::string::npos);
  }
}
