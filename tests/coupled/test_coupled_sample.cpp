#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>

#include "driver/viscometer_run.hpp"
#include "driver/viscometer_sample.hpp"
#include "io/scene_coupled.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/rates.hpp"
#include "kinetics/schedule.hpp"

using namespace thixodem;

namespace {
// A small viscometer: 300 particles of series 1 in a 40 mm beaker, a 16 mm disc, walls 2e4 N/m
// (dt ≈ 8 µs), two short levels. Settles in about a second of wall time.
const char* small_scene = R"(
test = "viscometer"
series = 1
rest_min = [0, 10]
seed = 3
threads = 1
[sample]
particles = 300
[beaker]
inner_diameter_mm = 40
[rotor]
diameter_mm = 16
immersion_mm = 7
[contact.wall]
k_n_N_per_m = 2e4
k_s_N_per_m = 2e4
[settle]
min_s = 0.15
max_s = 1.0
[protocol]
rpm = [5, 10]
level_duration_s = 5
[protocol.steady]
min_angle_deg = 2
window_angle_deg = 4
max_window_s = 0.15
[coupling]
macro_step_s = 0.02
)";

struct Fixture {
  io::CoupledScene scene = io::parse_coupled_scene(small_scene, "<small viscometer>");
  std::unique_ptr<driver::ViscometerAssembly> a;
  explicit Fixture(driver::CoupledSampleOptions options = {}) {
    options.ode = driver::population_options_for(scene);
    a = driver::assemble_viscometer(
        scene, [&](dem::World& w) { return driver::settle(w, scene.settle); }, options);
  }
};

long within(long a, long b) { return std::abs(a - b); }

// Every bond evaluates the network's one law (dem/bond_network.hpp): the stiffness set there is
// the stiffness of every bond.
void check_bonds_have(const dem::BondNetwork& b, double k_n, double k_s) {
  CHECK(b.law().k_n == k_n);
  CHECK(b.law().k_s == k_s);
}

// Every unit of a run, at most 2000 of them (a small scene needs a few hundred).
void run_to_end(driver::ViscometerRun& run) {
  for (int units = 0; !run.finished() && units < 2000; ++units) run.next();
  REQUIRE(run.finished());
}

kinetics::Segment segment(double duration_s, double rate) {
  kinetics::Segment s;
  s.label = rate > 0.0 ? "shear" : "rest";
  s.duration_s = duration_s;
  s.shear_rate_start_per_s = s.shear_rate_end_per_s = rate;
  return s;
}
}  // namespace

TEST_CASE("coupled: a rest takes no DEM step and brings classes and bond stiffness to the kinetics' targets") {
  Fixture f;
  REQUIRE(f.a->settling.converged);
  dem::World& w = *f.a->world;
  const std::uint64_t steps = w.step_count();
  const double t_dem = w.time_s();
  const driver::MacroRecord r = f.a->sample->rest(600.0);  // 10 min
  CHECK(w.step_count() == steps);
  CHECK(w.time_s() == t_dem);
  CHECK(r.t_s == Approx(600.0));
  // Eq 15 at rest, 10 min (audit P11 scaled): nearly all flocculated, a few clumped
  INFO("target " << r.target_clumped << "/" << r.target_flocculated << "/" << r.target_dispersed
       << " got " << r.clumped << "/" << r.flocculated << "/" << r.dispersed << " unmet "
       << r.unmet_flocculated << " refused " << r.bonds_refused);
  CHECK(r.target_clumped == r.clumped);
  CHECK(within(r.flocculated, r.target_flocculated) <= 1);
  CHECK(r.clumped + r.flocculated + r.dispersed == 300);
  CHECK(r.bonds > 0);
  CHECK(r.bonds_made == r.bonds);
  check_bonds_have(*f.a->bonds, r.k_nt_N_per_m, r.k_st_N_per_m);
  CHECK(r.k_nt_N_per_m == Approx(4854.61).margin(0.01));  // Eq 16, audit P10 (series 1, 10 min)
}

TEST_CASE("coupled: macro steps under the turning rotor conserve the sample and follow the targets") {
  Fixture f;
  f.a->sample->rest(600.0);
  dem::World& w = *f.a->world;
  w.set_wall_angular_speed(f.a->rotor_set, 10.0 * 2.0 * M_PI / 60.0);
  const std::uint64_t n = static_cast<std::uint64_t>(std::llround(0.02 / w.dt_s()));
  std::size_t broken = 0;
  for (int k = 0; k < 4; ++k) {
    f.a->sample->begin_macro_step();
    f.a->sample->step_dem(n);
    const driver::MacroRecord r = f.a->sample->end_macro_step(0.02);  // throws if not conserved
    CHECK(r.dem_window_s == Approx(0.02).epsilon(0.01));
    CHECK(r.shear_rate_dem_per_s > 0.0);
    CHECK(r.shear_rate_dem_per_s < 2.0 * (10.0 * 2.0 * M_PI / 60.0));  // sample mean < rotor's 2ω
    INFO("target " << r.target_clumped << "/" << r.target_flocculated << "/" << r.target_dispersed
         << " got " << r.clumped << "/" << r.flocculated << "/" << r.dispersed << " unmet "
         << r.unmet_flocculated << " broken " << r.bonds_broken_by_stress << " made " << r.bonds_made
         << " deleted " << r.bonds_deleted);
    CHECK(within(r.flocculated, r.target_flocculated) <= 1);
    CHECK(r.clumped >= r.target_clumped);
    check_bonds_have(*f.a->bonds, r.k_nt_N_per_m, r.k_st_N_per_m);
    CHECK(r.dt_ratio <= 0.2 + 1e-12);  // never above the safety fraction of the critical step
    broken += r.bonds_broken_by_stress;
  }
  CHECK(broken > 0);  // brittle bonds (audit §C): the rotor breaks some in every test
  // Counted per macro step, not logged per bond: the log would grow by every bond the planner
  // ends, into every checkpoint.
  CHECK_FALSE(f.a->bonds->keeps_break_log());
  CHECK(f.a->bonds->break_log().empty());
}

TEST_CASE("coupled: with the DEM's shear rate replaced by a fixed one, the kinetics are those of thixodem kinetics, bit for bit") {
  driver::CoupledSampleOptions o;
  o.fixed_shear_rate_per_s = 3.0;
  Fixture f(o);
  f.a->sample->rest(300.0);
  dem::World& w = *f.a->world;
  const std::uint64_t n = static_cast<std::uint64_t>(std::llround(0.02 / w.dt_s()));
  kinetics::Schedule schedule;
  schedule.t_start_s = 0.0;
  schedule.segments.push_back(segment(300.0, 0.0));
  for (int k = 0; k < 3; ++k) {
    f.a->sample->begin_macro_step();
    f.a->sample->step_dem(n);
    f.a->sample->end_macro_step(0.02);
    schedule.segments.push_back(segment(0.02, 3.0));
  }
  f.a->sample->advance_kinetics(4.94, 0.1);
  schedule.segments.push_back(segment(4.94, 3.0));
  kinetics::PopulationIntegrator integrator(kinetics::derive_rates(f.scene.kinetics),
                                            driver::population_options_for(f.scene));
  const kinetics::PopulationState ref = integrator.run(schedule).final_state();
  const kinetics::PopulationState got = f.a->sample->population();
  CHECK(got.t_s == ref.t_s);
  CHECK(got.x_h == ref.x_h);
  CHECK(got.x_d == ref.x_d);
  CHECK(got.x_f == ref.x_f);
}

TEST_CASE("coupled: a viscometer run of two tests ends with a loop per test") {
  Fixture f;
  driver::ViscometerRun run(f.scene, *f.a->sample, f.a->rotor_set);
  run_to_end(run);
  const auto& tests = run.progress().tests_done;
  REQUIRE(tests.size() == 2);
  CHECK(tests[0].rest_min == 0.0);
  CHECK(tests[1].rest_min == 10.0);
  CHECK(tests[1].t_start_min == 10.0);  // the paper's rest time: since mixing
  for (const auto& t : tests) {
    REQUIRE(t.levels.size() == 3);  // 5, 10 up; 5 down
    for (const auto& l : t.levels) {
      CHECK(l.torque_Nm > 0.0);
      CHECK(l.dem_window_s > 0.0);
      CHECK(l.dem_window_s <= 0.15 + 0.021);
    }
  }
  CHECK(f.a->sample->population().t_s == Approx(60.0 * 10.0 + 3 * 5.0));  // + 3 levels of 5 s
}

TEST_CASE("coupled: a rate scale multiplies every measured strain rate, and the kinetics get the scaled one") {
  // two samples in the same state take the same DEM steps; one scales its rates by one half
  Fixture f, g;
  for (Fixture* x : {&f, &g}) {
    x->a->sample->rest(600.0);
    x->a->world->set_wall_angular_speed(x->a->rotor_set, 10.0 * 2.0 * M_PI / 60.0);
    x->a->sample->begin_macro_step();
    x->a->sample->step_dem(static_cast<std::uint64_t>(std::llround(0.02 / x->a->world->dt_s())));
  }
  const driver::MacroRecord one = f.a->sample->end_macro_step(0.02, 1.0);
  const driver::MacroRecord half = g.a->sample->end_macro_step(0.02, 0.5);
  REQUIRE(one.shear_rate_dem_per_s > 0.0);
  CHECK(half.shear_rate_dem_per_s == 0.5 * one.shear_rate_dem_per_s);
  CHECK(half.shear_rate_p90_per_s == 0.5 * one.shear_rate_p90_per_s);
  CHECK(half.shear_rate_kinetics_per_s == half.shear_rate_dem_per_s);
  CHECK(one.shear_rate_kinetics_per_s == one.shear_rate_dem_per_s);
  CHECK_THROWS_AS(f.a->sample->end_macro_step(0.02, 0.0), std::invalid_argument);
}

TEST_CASE("coupled: a level slower than dem_min_rpm turns at that speed in the DEM, its kinetics by the strain's time") {
  std::string text = small_scene;
  text.replace(text.find("rest_min = [0, 10]"), 18, "rest_min = [0]");
  text.replace(text.find("level_duration_s = 5"), 20, "level_duration_s = 0.1\ndem_min_rpm = 10");
  Fixture f;  // the sample of the scene above; the run reads the protocol of this one
  f.scene = io::parse_coupled_scene(text, "<small viscometer, floor>");
  driver::ViscometerRun run(f.scene, *f.a->sample, f.a->rotor_set);
  dem::World& w = *f.a->world;
  const double ten_rpm = 10.0 * 2.0 * M_PI / 60.0;
  double physical_in_first_level = 0.0;
  int units = 0;
  while (!run.finished() && units < 2000) {
    const driver::ViscometerRow r = run.next();
    ++units;
    if (r.kind != driver::UnitKind::macro_step) continue;
    CHECK(r.dem_rpm == 10.0);  // 5 rpm and 10 rpm levels alike
    CHECK(w.wall_state(f.a->rotor_set).omega == Approx(ten_rpm));
    if (r.rpm == 5.0 && r.direction == driver::SweepDirection::up) {
      // the 5 rpm level's strain in the DEM takes twice the DEM time at 5 rpm, within its 0.1 s
      CHECK(r.macro.physical_s == Approx(std::min(2.0 * r.macro.dem_window_s, 0.1 - physical_in_first_level)));
      physical_in_first_level += r.macro.physical_s;
    }
  }
  REQUIRE(run.finished());
  const auto& levels = run.progress().tests_done.at(0).levels;
  REQUIRE(levels.size() == 3);
  CHECK(levels[0].dem_rpm == 10.0);
  // the level ends when the DEM has turned its physical rotation (0.1 s at 5 rpm = 0.05 s at 10)
  CHECK(levels[0].dem_window_s == Approx(0.06).margin(0.011));
  CHECK_FALSE(levels[0].steady);
  CHECK(levels[0].shear_rate_analytic_per_s == Approx(2.0 * 5.0 * 2.0 * M_PI / 60.0));  // the level's 2ω
  CHECK(physical_in_first_level == Approx(0.1));
  CHECK(f.a->sample->population().t_s == Approx(3 * 0.1));  // every level's duration, no more
}

TEST_CASE("coupled: the whole-level test turns every level by its physical rotation, then reads it with an error bar") {
  std::string text = small_scene;
  text.replace(text.find("rest_min = [0, 10]"), 18, "rest_min = [0]");
  text.replace(text.find("level_duration_s = 5"), 20, "level_duration_s = 0.12");
  text.replace(text.find("min_angle_deg = 2"), 17, "test = \"whole\"\nmin_angle_deg = 1\nbatch_angle_deg = 0.5\nmin_batches = 2");
  Fixture f;  // the sample of the scene above; the run reads the protocol of this one
  f.scene = io::parse_coupled_scene(text, "<small viscometer, whole levels>");
  driver::ViscometerRun run(f.scene, *f.a->sample, f.a->rotor_set);
  run_to_end(run);
  const auto& levels = run.progress().tests_done.at(0).levels;
  REQUIRE(levels.size() == 3);
  for (const auto& l : levels) {
    CHECK(l.dem_window_s == Approx(0.12).margin(0.021));  // the level's duration, to a macro step
    CHECK(l.dem_rpm == l.rpm);
    CHECK(std::isfinite(l.torque_sem_Nm));  // 5 rpm × 0.12 s = 3.6°: 5 batches after the warm-up
    CHECK(l.torque_sem_Nm > 0.0);
  }
  CHECK(f.a->sample->population().t_s == Approx(3 * 0.12));
}
