// The flow-table test (driver/flowtable_run.hpp, driver/flowtable_analysis.hpp): the scene's
// flow-table keys and their errors, the spread measured on constructed deposits whose
// diameters follow from their construction, a small run end to end, its determinism, its
// restart, and the command's outputs.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "driver/flowtable_analysis.hpp"
#include "driver/flowtable_run.hpp"
#include "io/input_error.hpp"
#include "io/scene_coupled.hpp"
#include "tests/support/cli_process.hpp"

using namespace thixodem;
namespace fs = std::filesystem;

namespace {

const std::string small_file = std::string(THIXODEM_SOURCE_DIR) + "/scenes/examples/small-flowtable.toml";

io::InputError error_for(const std::string& text) {
  try {
    io::parse_coupled_scene(text, "bad.toml");
  } catch (const io::InputError& e) {
    return e;
  }
  FAIL("scene accepted, expected an InputError:\n" << text);
  throw std::logic_error("unreachable");
}

void check(const io::InputError& e, long line, const std::string& key, const std::string& expectation) {
  INFO(e.what());
  CHECK(e.file() == "bad.toml");
  REQUIRE(e.line().has_value());
  CHECK(*e.line() == line);
  CHECK(e.key() == key);
  CHECK(std::string(e.what()).find(expectation) != std::string::npos);
}

// The small scene cut to one test time and fewer particles: a run of a few seconds.
io::CoupledScene tiny_scene(double rest_min) {
  io::CoupledScene s = io::read_coupled_scene(small_file);
  s.rest_min = {rest_min};
  s.sample.particles = 150;
  s.spread.max_s = 0.4;
  return s;
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("thixodem_flowtable_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Every number of an outcome but the wall-clock time.
void check_same(const driver::FlowTableOutcome& a, const driver::FlowTableOutcome& b) {
  nlohmann::json ja = driver::to_json(a), jb = driver::to_json(b);
  ja.erase("wall_s");
  jb.erase("wall_s");
  CHECK(ja == jb);
}

}  // namespace

TEST_CASE("flow-table scene: the paper's defaults, the keys with units, a fresh cone for any test times") {
  const io::CoupledScene s = io::parse_coupled_scene("test = \"flow-table\"\nseries = 2\n", "ft.toml");
  CHECK(s.test == io::CoupledTest::flow_table);
  CHECK(s.sample.particles == 4378);                 // §3.2
  CHECK(s.sample.density_kg_per_m3 == 2628.0);       // §3.2, series 2
  CHECK(s.rest_min == std::vector<double>{0.0, 10.0});  // Table 1
  CHECK(s.cone.top_diameter_m == Approx(0.040));     // §3.1
  CHECK(s.cone.bottom_diameter_m == Approx(0.090));
  CHECK(s.cone.height_m == Approx(0.075));
  CHECK(s.drops.count == 0);                         // the paper mentions no drops
  CHECK(s.wall_contact.friction == 0.4);             // Table 3: f^w
  const io::CoupledScene t = io::parse_coupled_scene(
      "test = \"flow-table\"\nseries = 1\nrest_min = [0, 0.5]\n[cone]\nlift_speed_mm_per_s = 20\n"
      "lift_height_mm = 150\n[drops]\ncount = 15\nheight_mm = 10\nperiod_s = 1\n[spread]\nmax_s = 2\n",
      "ft.toml");
  CHECK(t.rest_min == std::vector<double>{0.0, 0.5});  // no viscometer protocol to fit in between
  CHECK(t.cone.lift_speed_m_per_s == Approx(0.020));
  CHECK(t.cone.lift_height_m == Approx(0.150));
  CHECK(t.drops.count == 15);
  CHECK(t.drops.height_m == Approx(0.010));
  CHECK(t.spread.max_s == 2.0);
  CHECK(s.spread.steady_s == 0.5);   // the ruler's reading unchanged for 0.5 s (COUPLING.md §8.1)
  CHECK(s.spread.steady_mm == 0.5);
  const io::CoupledScene small = io::read_coupled_scene(small_file);
  CHECK(small.test == io::CoupledTest::flow_table);
  CHECK(small.sample.particles == 300);
}

TEST_CASE("flow-table scene: bad values and the other test's keys are errors naming file, line and key") {
  check(error_for("test = \"flow-table\"\nseries = 1\n[rotor]\n"), 3, "rotor", "belongs to a viscometer scene");
  check(error_for("test = \"flow-table\"\nseries = 1\n[protocol]\nrpm = [1]\n"), 3, "protocol", "viscometer");
  check(error_for("test = \"viscometer\"\nseries = 1\n[rotor]\n[cone]\nheight_mm = 75\n"), 4, "cone",
        "belongs to a flow-table scene");
  check(error_for("test = \"flow-table\"\nseries = 1\n[cone]\ntop_diameter_mm = 95\n"), 3, "cone",
        "wider at the bottom");
  check(error_for("test = \"flow-table\"\nseries = 1\n[cone]\nlift_speed_mm_per_s = 0\n"), 4,
        "cone.lift_speed_mm_per_s", "a lifting speed > 0 (mm/s)");
  check(error_for("test = \"flow-table\"\nseries = 1\n[drops]\ncount = -1\n"), 4, "drops.count",
        "a drop count in [0, 100]");
  check(error_for("test = \"flow-table\"\nseries = 1\n[drops]\ncount = 3\nperiod_s = 0.05\n"), 5,
        "drops.period_s", "twice the free fall");
  check(error_for("test = \"flow-table\"\nseries = 1\n[table]\ndiameter_mm = 80\n"), 3, "table",
        "wider than the cone's bottom");
  check(error_for("test = \"flow-table\"\nseries = 1\n[spread]\nmin_s = 2\nmax_s = 1\n"), 5, "spread.max_s",
        "max_s >= min_s");
  check(error_for("test = \"flow-table\"\nseries = 1\n[output]\nsnapshot_every_levels = 2\n"), 4,
        "output.snapshot_every_levels", "snapshot_every_s");
  check(error_for("test = \"flow-table\"\nseries = 1\n[cone]\nheight = 75\n"), 4, "cone.height", "");
  check(error_for("test = \"flow-table\"\nseries = 1\n[spread]\nsteady_s = -1\n"), 4, "spread.steady_s",
        "a DEM time >= 0");
  check(error_for("test = \"flow-table\"\nseries = 1\n[spread]\nsteady_mm = 0\n"), 4, "spread.steady_mm",
        "a length > 0 (mm)");
}

TEST_CASE("spread: a disc of known diameter with strays is measured as its diameter, the strays ignored") {
  // particles of radius r on a square grid of pitch 2r (touching) inside a circle of centre
  // radius R = 10·2r: the extreme centres lie on the axes at ±R, so each extent is 2R + 2r
  const double r = 1e-3, pitch = 2e-3, R = 10 * pitch;
  std::vector<dem::Vec3> x;
  std::vector<double> rad;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j)
      if (std::hypot(i * pitch, j * pitch) <= R + 1e-12) {
        x.emplace_back(i * pitch + 0.05, j * pitch - 0.02, r);  // off-centre: the rule has no origin
        rad.push_back(r);
      }
  const std::size_t deposit = x.size();
  // strays: one lone particle 3 mm beyond the disc's edge on +x (a gap of 3 mm > the 2 mm gap
  // allowed), a pair far out on −y; and one 1 mm beyond the edge on +y, within the gap: counted
  x.emplace_back(0.05 + R + r + 3e-3 + r, -0.02, r);
  rad.push_back(r);
  x.emplace_back(0.05, -0.02 - 0.08, r);
  x.emplace_back(0.05 + 2 * r, -0.02 - 0.08, r);
  rad.insert(rad.end(), 2, r);
  x.emplace_back(0.05, -0.02 + R + r + 1e-3 + r, r);
  rad.push_back(r);
  std::vector<std::uint8_t> in;
  const driver::SpreadMeasurement m = driver::measure_spread(x, rad, 2e-3, &in);
  CHECK(m.deposit_particles == deposit + 1);
  CHECK(m.strays == 3);
  CHECK(m.diameters_m[0] == Approx(2 * R + 2 * r));
  // along y the near particle extends the deposit: from −R − r to R + r + 1 mm + 2r
  CHECK(m.diameters_m[1] == Approx(2 * R + 2 * r + 1e-3 + 2 * r));
  CHECK(m.diameter_m == Approx(0.5 * (m.diameters_m[0] + m.diameters_m[1])));
  CHECK(m.height_m == Approx(2 * r));
  REQUIRE(in.size() == x.size());
  CHECK(in[deposit] == 0);
  CHECK(in[deposit + 3] == 1);
}

TEST_CASE("spread stillness: a still stretch grows while both diameters stay within the tolerance, a move restarts it") {
  driver::SpreadStillness still;
  CHECK(still.update(0.00, {100.0, 90.0}, 0.5) == 0.0);   // the first reading starts a stretch
  CHECK(still.update(0.05, {104.0, 95.0}, 0.5) == 0.0);   // still spreading: a new stretch
  CHECK(still.update(0.10, {104.3, 95.2}, 0.5) == Approx(0.05));
  CHECK(still.update(0.15, {104.5, 94.5}, 0.5) == Approx(0.10));  // both within 0.5 mm of (104, 95)
  CHECK(still.update(0.20, {104.6, 95.0}, 0.5) == 0.0);   // x moved 0.6 mm from the stretch's start
  CHECK(still.reference_mm[0] == 104.6);
  // a slow drift is measured from the stretch's start, not step to step: 0.2 mm per step
  // leaves the band after three steps however small each step is
  driver::SpreadStillness drift;
  double t = 0.0, d = 200.0, last = 0.0;
  for (int k = 0; k < 4; ++k, t += 0.05, d += 0.2) last = drift.update(t, {d, d}, 0.5);
  CHECK(last == 0.0);
}

TEST_CASE("spread: an ellipse gives its two axes and the spread is their mean") {
  // semi-axes (centres) a = 15·2r along x, b = 6·2r along y, on the touching square grid
  const double r = 1.5e-3, pitch = 3e-3, a = 15 * pitch, b = 6 * pitch;
  std::vector<dem::Vec3> x;
  std::vector<double> rad;
  for (int i = -15; i <= 15; ++i)
    for (int j = -6; j <= 6; ++j) {
      const double px = i * pitch, py = j * pitch;
      if ((px * px) / (a * a) + (py * py) / (b * b) <= 1.0 + 1e-12) {
        x.emplace_back(px, py, r);
        rad.push_back(r);
      }
    }
  const driver::SpreadMeasurement m = driver::measure_spread(x, rad, 0.5e-3);
  CHECK(m.strays == 0);
  CHECK(m.diameters_m[0] == Approx(2 * a + 2 * r));  // 93 mm
  CHECK(m.diameters_m[1] == Approx(2 * b + 2 * r));  // 39 mm
  CHECK(m.diameter_m == Approx(a + b + 2 * r));      // 66 mm
  CHECK(m.centre_m[0] == Approx(0.0).margin(1e-12));
  // nothing to measure: zeros
  const driver::SpreadMeasurement none = driver::measure_spread({}, {}, 1e-3);
  CHECK(none.diameter_m == 0.0);
  CHECK(none.deposit_particles == 0);
}

TEST_CASE("flow-table run: rolling resistance holds the small deposit together and brings it to rest") {
  // Without rolling resistance the small cone's spheres roll apart on the flat table (most of
  // them end as strays, docs/COUPLING.md §8.5); with it (docs/DEM.md "Rolling resistance") the
  // deposit stops as one heap.
  io::CoupledScene plain = io::read_coupled_scene(small_file);
  plain.rest_min = {0.0};
  plain.spread.max_s = 0.6;
  io::CoupledScene rolling = plain;
  rolling.particle_contact.rolling_friction = 0.3;
  rolling.wall_contact.rolling_friction = 0.3;
  driver::FlowTableRunOptions o;
  const driver::FlowTableOutcome a = driver::run_flow_table(plain, o).front();
  const driver::FlowTableOutcome b = driver::run_flow_table(rolling, o).front();
  INFO("without: " << a.spread_diameter_mm << " mm, " << a.strays << " strays; with: "
                   << b.spread_diameter_mm << " mm, " << b.strays << " strays");
  CHECK(a.strays > 150);
  CHECK(b.came_to_rest);
  CHECK((b.rest_criterion == "kinetic_energy" || b.rest_criterion == "spread_steady"));
  CHECK(b.strays < 30);
  CHECK(b.deposit_particles > 270);
  // a heap wider than the cone's 45 mm bottom and lower than the column stood
  CHECK(b.spread_diameter_mm > 45.0);
  CHECK(b.deposit_height_mm < b.lift_height_mm);
  // the ruler's criterion only ever ends a test earlier than the energy's alone
  io::CoupledScene energy_only = rolling;
  energy_only.spread.steady_s = 0.0;
  const driver::FlowTableOutcome c = driver::run_flow_table(energy_only, o).front();
  CHECK(c.rest_criterion != "spread_steady");
  CHECK(b.dem_time_s <= c.dem_time_s + 1e-9);
}

TEST_CASE("flow-table run: the column collapses as the cone rises, a rested sample starts flocculated and clumped") {
  driver::FlowTableRunOptions o;  // no directory: no files
  const std::vector<driver::FlowTableOutcome> fresh = driver::run_flow_table(tiny_scene(0.0), o);
  const std::vector<driver::FlowTableOutcome> rested = driver::run_flow_table(tiny_scene(10.0), o);
  REQUIRE(fresh.size() == 1);
  REQUIRE(rested.size() == 1);
  const driver::FlowTableOutcome& f = fresh.front();
  const driver::FlowTableOutcome& r = rested.front();
  INFO("fresh " << f.spread_diameter_mm << " mm, rested " << r.spread_diameter_mm << " mm");
  // The column collapses once the cone has risen. Whether its extent exceeds the cone's 45 mm bottom depends on how the small deposit breaks
  // up (its cohesionless spheres roll apart into strays: docs/COUPLING.md §8.5), so the
  // extent is not asserted here; bench/RESULTS.md reports it.
  for (const driver::FlowTableOutcome* t : {&f, &r}) {
    // the rim clears the settled column (its top + a particle diameter of 6 mm), and the
    // deposit ends lower than the column stood
    CHECK(t->deposit_height_mm < t->lift_height_mm - 6.0);
    CHECK(t->spread_diameter_mm > 0.0);
    CHECK(t->spread_diameter_mm == Approx(0.5 * (t->diameters_mm[0] + t->diameters_mm[1])));
    CHECK(t->deposit_particles + t->strays == 150);
    CHECK(t->dem_steps > 0);
    CHECK(t->dem_time_s >= t->lift_height_mm * 1e-3 / 0.2);  // the lift (200 mm/s) is part of it
  }
  // the state at the lift comes from the kinetics through the coupling layer: nothing bonded
  // right after mixing; after 10 min at rest flocculated (x_f ≈ 0.97 in series 1) and hydrated
  CHECK(f.x_f == 0.0);
  CHECK(f.bonds == 0);
  CHECK(f.clumps == 0);
  CHECK(r.x_f > 0.9);
  CHECK(r.bonds > 100);
  CHECK(r.clumped > 0);
  CHECK(r.k_nt_N_per_m > f.k_nt_N_per_m);  // Eq 16: the bonds stiffen with x_f
}

TEST_CASE("flow-table run: the same scene and thread count give the same outcome, no files without a directory") {
  const fs::path d = scratch("det");
  const fs::path cwd = fs::current_path();
  fs::current_path(d);
  driver::FlowTableRunOptions o;
  const auto a = driver::run_flow_table(tiny_scene(0.0), o);
  const auto b = driver::run_flow_table(tiny_scene(0.0), o);
  fs::current_path(cwd);
  REQUIRE(a.size() == 1);
  REQUIRE(b.size() == 1);
  check_same(a.front(), b.front());
  CHECK(fs::is_empty(d));
}

TEST_CASE("flow-table run: a run stopped mid-spread and restarted ends with the uninterrupted run's outcome") {
  const fs::path d = scratch("restart");
  io::CoupledScene s = tiny_scene(10.0);
  driver::FlowTableRunOptions whole;
  whole.dir = d / "whole";
  const driver::FlowTableRunResult w = driver::run_flow_table_run(s, whole);
  REQUIRE(w.finished);
  driver::FlowTableRunOptions part;
  part.dir = d / "part";
  int units = 0;
  part.after_unit = [&](const driver::FlowTableRow&) { return ++units < 8; };
  const driver::FlowTableRunResult p = driver::run_flow_table_run(s, part);
  CHECK(p.interrupted);
  CHECK(fs::exists(d / "part" / "rest-10min" / "checkpoint.h5"));
  CHECK_FALSE(fs::exists(d / "part" / "summary.json"));
  driver::FlowTableRunOptions again;
  again.dir = d / "part";
  again.restart_from = d / "part";
  const driver::FlowTableRunResult r = driver::run_flow_table_run(s, again);
  REQUIRE(r.finished);
  REQUIRE(r.tests.size() == 1);
  check_same(r.tests.front(), w.tests.front());
  // a checkpoint of another scene text is refused
  io::CoupledScene other = s;
  other.text += "\n# another scene\n";
  CHECK_THROWS_AS(driver::run_flow_table_run(other, again), io::InputError);
}

TEST_CASE("thixodem run: a flow-table scene writes summary.json (one entry per test time), the series, the snapshots") {
  const fs::path d = scratch("cmd");
  const auto r = test_support::run_program(THIXODEM_EXE, "run '" + small_file + "' --rest-min 0 -o out -q", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const nlohmann::json j = nlohmann::json::parse(test_support::slurp(d / "out" / "summary.json"));
  CHECK(j["test"] == "flow-table");
  CHECK(j["series"] == 1);
  CHECK(j["particles"] == 300);
  CHECK(j.contains("wall_s"));
  CHECK(j["units"]["diameter"] == "mm");
  REQUIRE(j["tests"].size() == 1);
  const nlohmann::json& t = j["tests"][0];
  CHECK(t["rest_min"] == 0.0);
  CHECK(t["diameters_mm"].size() == 2);
  CHECK(t["table1_diameter_mm"] == 210.0);  // Table 1, series 1, right after mixing
  CHECK(j["spread_diameter_mm"] == t["spread_diameter_mm"]);  // one test time: also at the top
  const fs::path td = d / "out" / "rest-0min";
  CHECK(fs::exists(td / "flowtable.csv"));
  CHECK(fs::exists(td / "dem.h5"));
  CHECK(fs::exists(td / "dem.xdmf"));
  CHECK(fs::exists(td / "outcome.json"));
  const std::string csv = test_support::slurp(td / "flowtable.csv");
  CHECK(csv.find("spread_diameter_mm") != std::string::npos);
  // bad input: exit 2 naming the key, nothing written
  std::ofstream(d / "bad.toml") << "test = \"flow-table\"\nseries = 1\n[beaker]\n";
  const auto bad = test_support::run_program(THIXODEM_EXE, "run bad.toml -o bad_out", d);
  CHECK(bad.status == 2);
  CHECK(bad.err.find("bad.toml:3: key 'beaker'") != std::string::npos);
  CHECK_FALSE(fs::exists(d / "bad_out"));
}

TEST_CASE("flow-table drops: the table rises by the drop height and falls back in the free-fall time, once per period") {
  io::CoupledScene s = tiny_scene(0.0);
  s.drops.count = 3;
  s.drops.height_m = 0.010;
  s.drops.period_s = 1.0;
  s.settle.max_s = s.settle.min_s;  // the sample's settling does not matter here
  auto a = driver::assemble_flowtable(s, [](dem::World&) { return driver::SettleResult{}; },
                                      driver::coupled_sample_options_for(s));
  driver::FlowTableTest t(s, *a->coupling.sample, a->walls, 0, 0.0);
  t.next();  // the rest: resolves the lift
  const double lift = t.lift_duration_s();
  REQUIRE(lift > 0.0);
  CHECK(t.cone_lift_at(0.5 * lift) == Approx(0.5 * t.progress().lift_height_m));
  CHECK(t.cone_lift_at(2.0 * lift) == Approx(t.progress().lift_height_m));
  // the fall of 10 mm under the world's gravity: sqrt(2 h / g) = 0.04515 s at g = 9.81 m/s²
  const double fall = std::sqrt(2.0 * 0.010 / 9.81), rise = 1.0 - fall;
  CHECK(t.table_z_at(0.5 * lift) == 0.0);               // no drop during the lift
  CHECK(t.table_z_at(lift + 0.5 * rise) == Approx(0.005));
  CHECK(t.table_z_at(lift + rise) == Approx(0.010));    // the top
  CHECK(t.table_z_at(lift + rise + 0.5 * fall) == Approx(0.005));
  CHECK(t.table_z_at(lift + 1.0 + 0.25 * rise) == Approx(0.0025));  // the second drop
  CHECK(t.table_z_at(lift + 3.0 + 0.5) == 0.0);         // after the last
  CHECK(t.drops_end_s() == Approx(lift + 3.0));
}

TEST_CASE("flow-table scenes: the bundled paper scenes read with the paper's values of their series") {
  const double density[3] = {2897.0, 2628.0, 2743.0};  // §3.2
  const double k_n[3] = {1200.0, 50.0, 35.0};           // Table 3
  for (int n = 1; n <= 3; ++n) {
    const io::CoupledScene s = io::read_coupled_scene(std::string(THIXODEM_SOURCE_DIR) +
                                                      "/scenes/paper/flowtable-series" + std::to_string(n) + ".toml");
    INFO("series " << n);
    CHECK(s.test == io::CoupledTest::flow_table);
    CHECK(*s.series == n);
    // the cone's own volume at a settled solid fraction of about 0.6 (CALIBRATION.md §8): N times
    // the mean sphere volume (4/3)π (b⁴ − a⁴)/(4(b − a)) over the frustum (π h/3)(R² + R r + r²)
    const double a = s.sample.r_min_m, b = s.sample.r_max_m;
    const double mean_volume = 4.0 / 3.0 * M_PI * (b * b * b * b - a * a * a * a) / (4.0 * (b - a));
    const double R = 0.5 * s.cone.bottom_diameter_m, r = 0.5 * s.cone.top_diameter_m;
    const double cone_volume = M_PI * s.cone.height_m / 3.0 * (R * R + R * r + r * r);
    CHECK(static_cast<double>(s.sample.particles) * mean_volume / cone_volume == Approx(0.60).margin(0.01));
    // the calibrated reading and values: fresh samples without bonds, one rolling resistance
    // for particles and table, bonds stronger than Table 4's by the calibrated factor
    CHECK(s.kinetics.units == kinetics::UnitReading::paper_table);
    CHECK(s.bonds.sigma_c_Pa == 550.0);  // Table 4, kept; the factor is separate
    CHECK(s.bonds.tau_c_Pa == 22.0);
    CHECK(s.bonds.strength_scale > 1.0);
    CHECK(s.particle_contact.rolling_friction > 0.0);
    CHECK(s.wall_contact.rolling_friction == s.particle_contact.rolling_friction);
    CHECK(s.sample.density_kg_per_m3 == density[n - 1]);
    CHECK(s.particle_contact.k_n == k_n[n - 1]);
    CHECK(s.rest_min == std::vector<double>{0.0, 10.0});
    CHECK(s.cone.bottom_diameter_m == Approx(0.090));
    CHECK(s.drops.count == 0);
    CHECK(s.dem.density_scale == 1.0);
    CHECK(driver::table1_diameter_mm(s.series, 0.0).has_value());
  }
  CHECK(*driver::table1_diameter_mm(2, 10.0) == 182.0);  // Table 1
  CHECK_FALSE(driver::table1_diameter_mm(2, 5.0).has_value());
}
