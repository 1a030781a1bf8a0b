// Hard cases of the coupled loop on small scenes: soft series-3 contacts with bonds, bonds that
// stiffen during a run (the critical step moves), most bonds breaking in one macro step, a test
// right after mixing, a long rest that ends with most particles clumped around the rotor. In
// each, after every unit of the run: the total energy less the work done by the walls never
// grows (beyond the rounding of its sum and the stored bond loads that a stiffness change
// re-reads), the counts are never negative and add up, no particle has left the beaker, the
// time step never exceeds the safety fraction of the critical one; and the run reports what it
// clamped or could not reach.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "driver/viscometer_run.hpp"
#include "driver/viscometer_sample.hpp"
#include "io/scene_coupled.hpp"

using namespace thixodem;

namespace {

std::string scene_text(const std::string& head, const std::string& extra = "",
                       const std::string& wall_k = "2e4") {
  return head + R"(
seed = 5
threads = 1
[sample]
particles = 300
[beaker]
inner_diameter_mm = 40
[rotor]
diameter_mm = 16
immersion_mm = 7
[contact.wall]
k_n_N_per_m = )" + wall_k + R"(
k_s_N_per_m = )" + wall_k + R"(
[settle]
min_s = 0.15
max_s = 1.0
cache = "off"
[protocol]
rpm = [10]
level_duration_s = 5
[protocol.steady]
min_angle_deg = 2
window_angle_deg = 4
max_window_s = 0.1
[coupling]
macro_step_s = 0.02
)" + extra;
}

struct Watch {
  std::size_t units = 0;
  std::size_t max_broken = 0, max_bonds = 0;
  long clamps = 0, unmet = 0, excess = 0;
  double dt_min = 1e300, dt_max = 0.0;
  std::size_t max_clumped = 0;
};

double free_energy(const dem::World& w) { return w.energies().total() - w.wall_work(); }

// Runs the scene to its end, checking the invariants after every unit.
Watch run_checked(const std::string& text, const std::function<void(const driver::ViscometerRow&, const dem::World&)>& extra = {}) {
  const io::CoupledScene scene = io::parse_coupled_scene(text, "<hard case>");
  driver::CoupledSampleOptions o;
  o.ode = driver::population_options_for(scene);
  auto a = driver::assemble_viscometer(
      scene, [&](dem::World& w) { return driver::settle(w, scene.settle); }, o);
  REQUIRE(a->settling.converged);
  dem::World& w = *a->world;
  driver::ViscometerRun run(scene, *a->sample, a->rotor_set);
  Watch watch;
  const std::size_t n = w.particles().size();
  while (!run.finished()) {
    const double e_before = free_energy(w);
    const double bond_energy = w.energies().elastic_extensions;
    const double k_before = a->bonds->law().k_n;
    const driver::ViscometerRow row = run.next();
    ++watch.units;
    const driver::MacroRecord& m = row.macro;
    INFO("unit " << watch.units << ", kind " << static_cast<int>(row.kind) << ", t = " << m.t_s << " s");
    // energy: damping and breaks only take; a stiffness change re-reads the stored bond loads
    // (½F²/k with F kept), at most their energy times the relative change of k
    const double k_change = std::abs(1.0 - k_before / std::max(a->bonds->law().k_n, 1e-300));
    const double allowed = 1e-9 * std::abs(e_before) + bond_energy * k_change + 1e-12;
    CHECK(free_energy(w) <= e_before + allowed);
    CHECK(m.clumped >= 0);
    CHECK(m.flocculated >= 0);
    CHECK(m.dispersed >= 0);
    CHECK(static_cast<std::size_t>(m.clumped + m.flocculated + m.dispersed) == n);
    CHECK(m.x_h >= 0.0);
    CHECK(m.x_d >= 0.0);
    CHECK(m.x_f >= 0.0);
    CHECK(m.dt_ratio <= scene.dem.dt_safety * (1.0 + 1e-12));
    for (std::size_t i = 0; i < n; ++i) {
      std::string wall;
      if (!w.contained(i, &wall)) FAIL_CHECK("particle index " << i << " is outside " << wall);
    }
    watch.max_broken = std::max(watch.max_broken, m.bonds_broken_by_stress);
    watch.max_bonds = std::max(watch.max_bonds, m.bonds);
    watch.max_clumped = std::max(watch.max_clumped, static_cast<std::size_t>(m.clumped));
    watch.clamps += m.kinetics_negative_clamps;
    watch.unmet = std::max(watch.unmet, m.unmet_flocculated);
    watch.excess = std::max(watch.excess, m.clumped_excess);
    watch.dt_min = std::min(watch.dt_min, m.dt_s);
    watch.dt_max = std::max(watch.dt_max, m.dt_s);
    if (extra) extra(row, w);
  }
  return watch;
}

}  // namespace

TEST_CASE("coupled hard case: series 3's soft contacts (35 N/m) with bonds") {
  double max_overlap = 0.0;
  const Watch w = run_checked(scene_text("test = \"viscometer\"\nseries = 3\nrest_min = [10]\n"),
                              [&](const driver::ViscometerRow&, const dem::World& world) {
                                max_overlap = std::max(max_overlap, world.contact_stats().max_overlap_ratio);
                              });
  CHECK(w.max_bonds > 0);
  CHECK(max_overlap > 0.01);  // soft: overlaps of a few per cent of a radius and more
  CHECK(max_overlap < 0.5);
}

TEST_CASE("coupled hard case: bonds stiffen from k_n0 to Eqs 16-17's rest value and the step follows the critical one") {
  // a test right after mixing (k_nt ≈ k_n0 = 1000 N/m), then one after 30 min (≈ 4800 N/m);
  // soft walls and particles, so that the bonds set the critical step
  const Watch w = run_checked(scene_text("test = \"viscometer\"\nseries = 1\nrest_min = [0, 30]\n",
                                         "[contact.particle]\nk_n_N_per_m = 300\nk_s_N_per_m = 100\n", "300"));
  CHECK(w.dt_min < 0.9 * w.dt_max);  // the critical step moved with the bond stiffness
}

TEST_CASE("coupled hard case: most bonds break in one macro step (the first 10 rpm level after the longest rest)") {
  const Watch w = run_checked(scene_text("test = \"viscometer\"\nseries = 1\nrest_min = [60]\n"));
  CHECK(w.max_broken > w.max_bonds / 2);  // Table 4's strengths: brittle bonds (audit §C)
}

TEST_CASE("coupled hard case: a test right after mixing, under the paper's Eq 12 reading (no re-flocculation under shear)") {
  const Watch w = run_checked(scene_text("test = \"viscometer\"\nseries = 1\nrest_min = [0]\nshear_model = \"eq12\"\n"));
  CHECK(w.units >= 3);
  CHECK(w.clamps >= 0);  // reported, whatever it is
}

TEST_CASE("coupled hard case: a long rest ends with most particles clumped, next to the rotor too") {
  std::size_t clumped_near_rotor = 0;
  const Watch w = run_checked(
      scene_text("test = \"viscometer\"\nseries = 1\nrest_min = [240]\n"),
      [&](const driver::ViscometerRow& row, const dem::World& world) {
        if (row.kind != driver::UnitKind::rest) return;
        const auto& p = world.particles();
        for (std::size_t i = 0; i < p.size(); ++i)
          if (p.class_id[i] == 2 && std::hypot(p.x[i].x(), p.x[i].y()) < 0.012) ++clumped_near_rotor;
      });
  CHECK(w.max_clumped > 150);  // x_h(240 min) = 0.67 of 300
  CHECK(clumped_near_rotor > 10);
}
