// The paper's hard parameters (the engine's "hard cases"): in each, total energy never grows without
// work done on the system, no particle escapes the walls, and the maximum overlap is reported.
#include "dem_test_support.hpp"

#include "dem/packing.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;

namespace {

// A square box of side `side` (four planes) on a floor.
void add_box(World& w, double side) {
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  for (int k = 0; k < 4; ++k) {
    const double a = k * pi / 2;
    const Vec3 n(-std::cos(a), -std::sin(a), 0.0);
    w.add_wall_set(make_plane("side" + std::to_string(k), -0.5 * side * n, n));
  }
}

void pack_box(World& w, std::size_t count, double side, double height, double r_min, double r_max,
              double rho, std::uint64_t seed) {
  PackingSpec spec;
  spec.count = count;
  spec.r_min = r_min;
  spec.r_max = r_max;
  spec.seed = seed;
  spec.region.box_min = Vec3(-0.5 * side, -0.5 * side, 0.0);
  spec.region.box_max = Vec3(0.5 * side, 0.5 * side, height);
  for (const auto& s : random_loose_packing(spec)) w.add_particle(s.x, s.radius, rho);
}

bool all_contained(const World& w) {
  for (std::size_t i = 0; i < w.particles().size(); ++i)
    if (!w.contained(i)) return false;
  return true;
}

// Runs `blocks` × `per_block` steps; checks E(t) − W(t) never rises by more than `tol` (J) and
// returns the largest overlap ratio seen.
double run_checked(World& w, int blocks, int per_block, double tol, double& max_rise) {
  double max_overlap = 0.0;
  max_rise = advance_watching_energy(w, blocks, static_cast<std::uint64_t>(per_block), [&] {
               max_overlap = std::max(max_overlap, w.contact_stats().max_overlap_ratio);
             }).max_rise_J;
  CHECK(max_rise <= tol);
  return max_overlap;
}

}  // namespace

TEST_CASE("hard case: wall stiffness 2e6 N/m against particle stiffness 35 N/m (series 3)") {
  // Table 3 series 3 particles (k_n 35, k_s 15, f 0.2) and walls (2e6, 2e6, 0.4), Table 4
  // damping C_n 0.3, C_s 0.1: a 6e4 contrast; Δt is set by the wall's tangential mode.
  const ContactParams pp{35.0, 15.0, 0.3, 0.1, 0.2};
  const ContactParams pw{2.0e6, 2.0e6, 0.3, 0.1, 0.4};
  WorldConfig c;
  c.dt_safety = 0.5;
  c.threads = 1;
  World w(c, pp, pw);
  pack_box(w, 40, 0.02, 0.02, 1.5e-3, 3.0e-3, 2743.0, 3);
  add_box(w, 0.02);
  w.initialize();
  INFO("dt = " << w.dt_s() << " s, dt_crit = " << w.time_step().dt_crit_s << " s ("
               << w.time_step().limited_by << ")");
  CHECK(w.time_step().limited_by.find("particle-wall tangential") != std::string::npos);
  CHECK(w.time_step().dt_crit_s < 5e-6);  // audit §C: 2.9–4.5 µs
  const double drop_scale = w.energies().gravitational;
  double rise = 0.0;
  const double max_overlap = run_checked(w, 40, 1000, 1e-9 * drop_scale, rise);  // 80 ms
  WARN("stiffness contrast: max overlap " << max_overlap << " r, largest energy rise " << rise << " J");
  CHECK(all_contained(w));
  CHECK(max_overlap > 0.0);
  CHECK(max_overlap < 0.5);
}

TEST_CASE("hard case: soft contacts overlap 10–30 % of a radius at the bottom of a 75 mm column") {
  // Series 3 springs (35/15 N/m, Table 3), radii 1.5–3 mm, ρ = 2743: the bottom contacts of a
  // 75 mm column carry ~0.13–0.27 r (audit §C: hydrostatic p = ρ_b g h on (2r)²/2 per contact).
  // The column is built with series-1 springs (a fall onto 35 N/m springs would overlap ~r on
  // impact), then softened to series 3 at rest and left to creep to equilibrium. Walls are
  // frictionless (no Janssen arching): at rest the floor carries the whole weight.
  const ContactParams stiff{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams soft{35.0, 15.0, 0.3, 0.1, 0.2};
  const ContactParams soft_wall{35.0, 15.0, 0.3, 0.1, 0.0};
  WorldConfig c;
  c.dt_s = 6e-5;
  c.threads = 1;
  World w(c, stiff, ContactParams{1200.0, 200.0, 0.3, 0.1, 0.0});
  const double side = 0.02;
  pack_box(w, 400, side, 0.18, 1.5e-3, 3.0e-3, 2743.0, 9);
  add_box(w, side);
  w.initialize();
  w.advance(5000);  // 0.3 s: fallen and at rest on stiff springs
  w.set_contact_params(soft, soft_wall);
  w.set_time_step(0.3 * w.time_step().dt_crit_s);
  INFO("soft phase dt = " << w.dt_s() << " s");
  const double drop_scale = w.energies().gravitational;
  double rise = 0.0;
  double max_overlap = run_checked(w, 12, 250, 1e-7 * drop_scale, rise);
  // the column's slow mode still rings (soft springs, weak modal damping): average the floor
  // load and the floor overlaps over the next 0.6 s (momentum balance: the time-averaged floor
  // force of a column oscillating about rest is its weight)
  double weight = 0.0;
  for (std::size_t i = 0; i < w.particles().size(); ++i) weight += w.particles().mass[i] * 9.81;
  double floor_force = 0.0, mean_floor = 0.0, prev = w.energies().total();
  int n_floor = 0;
  const int samples = 2000;
  for (int k = 0; k < samples; ++k) {
    w.step();
    floor_force += -w.wall_state(0).force.z() / samples;
    if (k % 100 == 0) {
      double sum = 0.0;
      int n = 0;
      for (const auto& wc : w.wall_contacts())
        if (wc.wall_set == 0) {
          sum += wc.overlap / w.particles().radius[wc.particle];
          ++n;
        }
      mean_floor += sum / n / (samples / 100);
      n_floor = n;
      max_overlap = std::max(max_overlap, w.contact_stats().max_overlap_ratio);
      const double now = w.energies().total();
      CHECK(now <= prev + 1e-7 * drop_scale);
      prev = now;
    }
  }
  double z_top = 0.0;
  for (std::size_t i = 0; i < w.particles().size(); ++i)
    z_top = std::max(z_top, w.particles().x[i].z() + w.particles().radius[i]);
  WARN("soft column: height " << z_top * 1e3 << " mm, floor contacts " << n_floor
                              << ", mean floor overlap " << mean_floor << " r, max overlap "
                              << max_overlap << " r, floor force / weight " << floor_force / weight);
  CHECK(all_contained(w));
  CHECK(floor_force == Approx(weight).epsilon(0.01));  // equilibrium on average
  CHECK(z_top == Approx(0.075).epsilon(0.1));
  // the regime of the soft series: audit §C estimates 0.135 r (r = 1.5 mm) to 0.27 r (3 mm)
  CHECK(mean_floor > 0.135 * 0.7);
  CHECK(mean_floor < 0.27 * 1.3);
  // reported (of the smaller radius of a pair); the softening's dynamic overshoot included
  CHECK(max_overlap < 1.0);
}

TEST_CASE("hard case: a rotor at 10 rpm in a dense packing") {
  // Settle 400 spheres around a rotor in a small beaker, then turn it at 10 rpm: the work the
  // rotor does is all that may raise the energy, it resists (torque against ω), no escapes.
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams pw{2.0e3, 2.0e3, 0.3, 0.1, 0.4};
  WorldConfig c;
  c.dt_safety = 0.3;
  c.threads = 1;
  World w(c, pp, pw);
  PackingSpec spec;
  spec.count = 400;
  spec.r_min = 1.5e-3;
  spec.r_max = 2.0e-3;
  spec.seed = 21;
  spec.region.shape = PackingRegion::Shape::annulus;
  spec.region.rho_min = 0.0065;
  spec.region.rho_max = 0.022;
  spec.region.z_min = 0.0;
  spec.region.z_max = 0.08;
  for (const auto& s : random_loose_packing(spec)) w.add_particle(s.x, s.radius, rho_s1);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.add_wall_set(make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), 0.022, 0.0, 0.09, false,
                               false, Containment::inside));
  WallSet rotor = make_cylinder("rotor", Vec3::Zero(), Vec3::UnitZ(), 0.005, 0.003, 0.09, true,
                                true, Containment::outside);
  const std::size_t k = w.add_wall_set(std::move(rotor));
  w.initialize();
  w.advance(static_cast<std::uint64_t>(0.2 / w.dt_s()));  // settle 0.2 s
  const double rpm10 = 10.0 * 2.0 * pi / 60.0;
  w.set_wall_angular_speed(k, rpm10);
  const double scale = w.energies().gravitational;
  double rise = 0.0;
  const double max_overlap = run_checked(w, 20, 200, 1e-7 * scale, rise);
  double torque = 0.0;
  const int n = 200;
  for (int s = 0; s < n; ++s) {
    w.step();
    torque += w.wall_state(k).torque.z() / n;
  }
  WARN("rotor at 10 rpm: torque " << torque << " N m, work " << w.wall_state(k).work
                                  << " J, max overlap " << max_overlap << " r");
  CHECK(torque < 0.0);                 // the packing resists the rotor
  CHECK(w.wall_state(k).work > 0.0);   // the rotor does work on the packing
  CHECK(all_contained(w));
  CHECK(max_overlap < 0.2);
}

TEST_CASE("hard case: dt near its limit — stable, dissipative, contained") {
  // The lightest pair's critical step at 0.95: a settling packing must stay bounded.
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.2};
  WorldConfig c;
  c.threads = 1;
  World probe(c, pp, pp);
  pack_box(probe, 150, 0.02, 0.06, 1.5e-3, 3.0e-3, rho_s1, 4);
  add_box(probe, 0.02);
  probe.initialize();
  c.dt_s = 0.95 * probe.time_step().dt_crit_s;
  World w(c, pp, pp);
  pack_box(w, 150, 0.02, 0.06, 1.5e-3, 3.0e-3, rho_s1, 4);
  add_box(w, 0.02);
  w.initialize();
  CHECK(w.time_step().ratio == Approx(0.95).epsilon(1e-12));
  const double scale = w.energies().gravitational;
  double rise = 0.0;
  const double max_overlap = run_checked(w, 40, 100, 1e-4 * scale, rise);
  WARN("dt = 0.95 dt_crit: max overlap " << max_overlap << " r, largest energy rise " << rise << " J");
  CHECK(all_contained(w));
  CHECK(max_overlap < 0.2);
}
