// The engine's hard cases: the paper's own parameters. In each, the total energy never grows
// without work done on the system (static walls do none; a moving wall's work is
// World::wall_work()), no particle escapes the walls, and the run reports its maximum overlap
// (World::contact_stats(), checked here against an overlap computed from the positions).
//
// Energy: EnergyAudit (physics_support.hpp) checks every step against an upper bound of what
// the scheme itself may add, contact by contact; a larger rise is energy the model created.
#include <catch2/catch.hpp>

#include <string>

#include "dem/rng.hpp"
#include "physics_support.hpp"

using namespace dem_physics;
using thixodem::dem::Containment;
using thixodem::dem::make_cylinder;
using thixodem::dem::make_disc_rotor;
using thixodem::dem::make_plane;

namespace {

constexpr double rho3 = 2743.0;  // series 3 density
// Series 3 (Tables 3 and 4): particles k_n = 35, k_s = 15 N/m, f^p = 0.2; walls 2e6 N/m both,
// f^w = 0.4; C_n = 0.3, C_s = 0.1.
const ContactParams s3_particles{35.0, 15.0, 0.3, 0.1, 0.2};
const ContactParams s3_walls{2e6, 2e6, 0.3, 0.1, 0.4};

// Largest overlap / radius from the positions alone: all pairs (O(N²), small N) and the
// beaker (cylinder of radius R about the z axis, floor z = 0).
double overlap_from_positions(const World& w, double R) {
  const Particles& p = w.particles();
  double worst = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = p.radius[i] + p.radius[j] - (p.x[j] - p.x[i]).norm();
      worst = std::max(worst, d / std::min(p.radius[i], p.radius[j]));
    }
    const double rho_i = std::hypot(p.x[i].x(), p.x[i].y());
    worst = std::max(worst, (rho_i + p.radius[i] - R) / p.radius[i]);
    worst = std::max(worst, (p.radius[i] - p.x[i].z()) / p.radius[i]);
  }
  return worst;
}

bool all_contained(const World& w) {
  for (std::size_t i = 0; i < w.particles().size(); ++i)
    if (!w.contained(i)) return false;
  return true;
}

}  // namespace

TEST_CASE("hard case series 3 stiffness contrast: walls 2e6 N/m vs particles 35 N/m in a small column") {
  // 40 series 3 spheres (r 1.5–3 mm) in a 10 mm-radius beaker, thrown down at 0.2 m/s onto
  // the floor and each other; the step is set by the wall (sub-microsecond), the particle
  // contacts are 6e4 times softer. 25 ms of impacts.
  const double R = 0.01;
  WorldConfig c;
  c.threads = 1;
  World w(c, s3_particles, s3_walls);
  thixodem::dem::PackingSpec s;
  s.count = 40;
  s.r_min = 1.5e-3;
  s.r_max = 3e-3;
  s.seed = 17;
  s.region.shape = thixodem::dem::PackingRegion::Shape::annulus;
  s.region.rho_max = R;
  s.region.z_min = 0.0;
  s.region.z_max = 0.03;
  for (const auto& q : thixodem::dem::random_loose_packing(s))
    w.add_particle(q.x, q.radius, rho3, Vec3(0.0, 0.0, -0.2));
  w.add_wall_set(make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), R, 0.0, 0.04, true, true,
                               Containment::inside));
  w.initialize();
  const double dt = w.dt_s();
  EnergyAudit audit(w);
  double max_overlap = 0.0, max_wall_overlap = 0.0, v_max = 0.0;
  bool contained = true, overlap_agrees = true;
  std::uint64_t wall_contact_steps = 0;
  while (w.time_s() < 0.025) {
    v_max = std::max(v_max, max_speed(w));
    w.step();
    audit.check(w);
    if (w.step_count() % 250 == 0) {
      const auto st = w.contact_stats();
      wall_contact_steps += st.particle_wall;
      max_overlap = std::max(max_overlap, st.max_overlap_ratio);
      const double own = overlap_from_positions(w, R);
      overlap_agrees = overlap_agrees && std::abs(st.max_overlap_ratio - std::max(own, 0.0)) < 1e-12;
      contained = contained && all_contained(w);
      for (const auto& wc : w.wall_contacts())
        max_wall_overlap = std::max(max_wall_overlap, wc.overlap / w.particles().radius[wc.particle]);
    }
  }
  // Overlap bounds from the impact solution: δ_max ≤ v √(m*/k) (undamped, the largest), with
  // v ≤ 2 × the top speed for a pair
  const double m_big = mass_of(3e-3, rho3);
  const double pair_bound = 2.0 * v_max * std::sqrt(0.5 * m_big / s3_particles.k_n) / 1.5e-3;
  const double wall_bound = v_max * std::sqrt(m_big / s3_walls.k_n) / 1.5e-3 + m_big * 9.81 * 40 / s3_walls.k_n / 1.5e-3;
  INFO("dt = " << dt << " s (" << w.time_step().dt_s / w.time_step().dt_crit_s << " of dt_crit, "
       << w.time_step().limited_by << "), steps " << w.step_count() << ", largest energy rise "
       << audit.max_rise << " J, largest rise / tolerance " << audit.max_ratio << " at step "
       << audit.worst_step << " (tolerance " << audit.worst_tolerance << " J), top speed " << v_max
       << " m/s, max overlap " << max_overlap
       << " r (pair bound " << pair_bound << "), wall overlap " << max_wall_overlap
       << " r (bound " << wall_bound << ")");
  CHECK(dt < 1e-6);
  CHECK(wall_contact_steps > 0);
  CHECK(audit.max_ratio <= 1.0);
  CHECK(contained);
  CHECK(overlap_agrees);
  CHECK(max_overlap > 0.0);
  CHECK(max_overlap <= pair_bound);
  CHECK(max_wall_overlap <= wall_bound);
}

// Ten 3 mm series 3 spheres stacked on the axis of a tube (radius 3.3 mm, floor at 0). Static
// solution: the contact below the k-th sphere from the top carries k m g, so its overlap is
// k m g / k_n (the particle law, not a series combination); the bottom pair holds
// 9 m g / 35 N/m = 0.26 r, the floor 10 m g / k_w. The walls are softened to 1e4 N/m (the
// particle springs are the subject; with 2e6 N/m the steps would be 50× more).
// A chain this soft rings for seconds (lowest mode 8 Hz, damped only through relative
// velocities), so the stack starts at the analytic equilibrium (initial-overlap tolerance
// raised to 0.3), and the dynamic variant throws the top sphere down at 0.1 m/s with the
// spheres staggered sideways by ±0.02 r, so the column buckles against the tube.
namespace {
constexpr int stack_n = 10;
constexpr double stack_r = 3e-3;
const ContactParams stack_walls{1e4, 1e4, 0.3, 0.1, 0.4};

void soft_stack(World& w, double stagger, double v_top) {
  const double W = mass_of(stack_r, rho3) * 9.81;
  double z = stack_r - stack_n * W / stack_walls.k_n;
  for (int k = 0; k < stack_n; ++k) {
    const double x = stagger * stack_r * (k % 2 == 0 ? 1.0 : -1.0);
    w.add_particle(Vec3(x, 0.0, z), stack_r, rho3, Vec3(0.0, 0.0, k == stack_n - 1 ? -v_top : 0.0));
    const double delta = (stack_n - 1 - k) * W / s3_particles.k_n;  // below particle k + 1
    const double gap = 2.0 * stack_r - delta;
    z += std::sqrt(gap * gap - std::pow(2.0 * stagger * stack_r, 2));
  }
  w.add_wall_set(make_cylinder("tube", Vec3::Zero(), Vec3::UnitZ(), 1.1 * stack_r, 0.0, 0.1, true,
                               false, Containment::inside));
}
}  // namespace

TEST_CASE("hard case soft column: bottom overlaps of 26 percent of a radius hold the static load") {
  const double W = mass_of(stack_r, rho3) * 9.81;
  WorldConfig c;
  c.threads = 1;
  c.overlap_tolerance = 0.3;
  World w(c, s3_particles, stack_walls);
  soft_stack(w, 0.0, 0.0);
  w.initialize();
  while (w.time_s() < 0.3) w.step();
  const Particles& p = w.particles();
  const auto st = w.contact_stats();
  double worst_pair_error = 0.0;
  for (int k = 0; k + 1 < stack_n; ++k) {  // pair between particles k and k+1 (ids from the bottom)
    const double delta = 2.0 * stack_r - (p.x[w.index_of(k + 1)] - p.x[w.index_of(k)]).norm();
    const double expected = (stack_n - 1 - k) * W / s3_particles.k_n;
    worst_pair_error = std::max(worst_pair_error, std::abs(delta - expected) / expected);
  }
  const double floor_delta = stack_r - p.x[w.index_of(0)].z();
  const double bottom_expected = (stack_n - 1) * W / (s3_particles.k_n * stack_r);
  INFO("max overlap reported " << st.max_overlap_ratio << " r (static analytic " << bottom_expected
       << " r), worst pair overlap error " << worst_pair_error << ", floor overlap " << floor_delta
       << " m (analytic " << stack_n * W / stack_walls.k_n << "), KE " << kinetic_energy(w) << " J");
  CHECK(bottom_expected > 0.1);
  CHECK(bottom_expected < 0.3);
  CHECK(st.max_overlap_ratio == Approx(bottom_expected).epsilon(1e-9));
  CHECK(worst_pair_error < 1e-9);
  CHECK(floor_delta == Approx(stack_n * W / stack_walls.k_n).epsilon(1e-9));
  CHECK(st.particle_particle == stack_n - 1);
  CHECK(st.particle_wall == 1);
  CHECK(kinetic_energy(w) < 1e-20);  // it stays at rest: the forces balance the weights
  CHECK(all_contained(w));
}

TEST_CASE("hard case soft column buckling: energy never grows and nothing escapes at 10 to 30 percent overlaps") {
  WorldConfig c;
  c.threads = 1;
  c.overlap_tolerance = 0.3;
  World w(c, s3_particles, stack_walls);
  soft_stack(w, 0.02, 0.1);
  w.initialize();
  EnergyAudit audit(w);
  double max_overlap = 0.0;
  bool contained = true, overlap_agrees = true;
  while (w.time_s() < 0.3) {
    w.step();
    audit.check(w);
    if (w.step_count() % 100 == 0) {
      contained = contained && all_contained(w);
      const double reported = w.contact_stats().max_overlap_ratio;
      max_overlap = std::max(max_overlap, reported);
      overlap_agrees = overlap_agrees &&
                       std::abs(reported - std::max(0.0, overlap_from_positions(w, 1.1 * stack_r))) < 1e-12;
    }
  }
  INFO("largest energy rise " << audit.max_rise << " J, largest rise / tolerance " << audit.max_ratio
       << " at step " << audit.worst_step << ", max overlap " << max_overlap << " r, steps "
       << w.step_count());
  CHECK(audit.max_ratio <= 1.0);
  CHECK(contained);
  CHECK(overlap_agrees);
  CHECK(max_overlap > 0.26);  // at least the static bottom overlap, plus the throw
  CHECK(max_overlap < 0.5);
}

TEST_CASE("hard case rotor at 10 rpm in a dense packing: energy change never exceeds the rotor's work") {
  // About 230 spheres (r 1.5–3 mm, series 1 springs) settle for 0.12 s in an 18 mm-radius
  // beaker into a 20 mm deep bed around a still 32-facet disc rotor (radius 10 mm, 4 mm thick,
  // 8 sides, centre 10 mm above the floor); then the rotor turns at 10 rpm for 40 ms. The
  // walls' springs are 1e4 / 2e3 N/m (softer than Table 3's 2e6 so that the 0.16 s take 8600
  // steps; audit convention 6).
  // The rotor is the only moving wall: E(t) − E(t0) ≤ W_rotor(t) − W_rotor(t0) at every step,
  // within EnergyAudit's per-step bound; its power is −T_z ω exactly; the torque opposes it.
  const double R = 0.018, omega = 10.0 * 2.0 * pi / 60.0, t_spin = 0.12;
  const Vec3 hub(0.0, 0.0, 0.010);
  const double rotor_r = 0.010, rotor_h = 0.004;
  const ContactParams s1{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams walls{1e4, 2e3, 0.3, 0.1, 0.4};
  WorldConfig c;
  c.threads = 1;
  World w(c, s1, walls);
  thixodem::dem::PackingSpec s;
  s.count = 250;
  s.r_min = 1.5e-3;
  s.r_max = 3e-3;
  s.seed = 23;
  s.region.shape = thixodem::dem::PackingRegion::Shape::annulus;
  s.region.rho_max = R;
  s.region.z_min = 0.0;
  s.region.z_max = 0.045;
  for (const auto& q : thixodem::dem::random_loose_packing(s)) {
    const bool in_rotor_slab = std::abs(q.x.z() - hub.z()) < 0.5 * rotor_h + q.radius &&
                               std::hypot(q.x.x(), q.x.y()) < rotor_r + q.radius;
    if (!in_rotor_slab) w.add_particle(q.x, q.radius, 2897.0);
  }
  w.add_wall_set(make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), R, 0.0, 0.05, true, false,
                               Containment::inside));
  auto rotor = make_disc_rotor("rotor", hub, Vec3::UnitZ(), rotor_r, rotor_h, 8);
  REQUIRE(rotor.element_count() == 32);
  rotor.motion.omega_t_s = {0.0, t_spin, t_spin};
  rotor.motion.omega_rad_s = {0.0, 0.0, omega};
  const std::size_t rotor_set = w.add_wall_set(rotor);
  w.initialize();
  const std::size_t n = w.particles().size();
  while (w.time_s() < t_spin) w.step();
  EnergyAudit audit(w);
  const double E0 = w.energies().total(), W0 = w.wall_work();
  double worst_balance = -1e300, torque_sum = 0.0, worst_power_identity = 0.0;
  bool contained = true;
  std::uint64_t steps = 0, rotor_contacts = 0;
  while (w.time_s() < t_spin + 0.04) {
    w.step();
    audit.check(w);
    const auto& rs = w.wall_state(rotor_set);
    worst_balance = std::max(worst_balance, (w.energies().total() - E0) - (w.wall_work() - W0));
    torque_sum += rs.torque.z();
    rotor_contacts += rs.contacts;
    worst_power_identity = std::max(worst_power_identity, std::abs(rs.power + rs.torque.z() * omega));
    ++steps;
    if (steps % 200 == 0) contained = contained && all_contained(w);
  }
  const auto st = w.contact_stats();
  INFO(n << " particles, " << steps << " rotating steps, rotor work " << w.wall_work() - W0
       << " J, energy change " << w.energies().total() - E0 << " J, worst (ΔE − ΔW) "
       << worst_balance << " J, largest rise / tolerance " << audit.max_ratio << " at step "
       << audit.worst_step << ", mean rotor torque " << torque_sum / static_cast<double>(steps)
       << " N m, rotor contacts per step " << static_cast<double>(rotor_contacts) / static_cast<double>(steps)
       << ", max overlap " << st.max_overlap_ratio << " r");
  CHECK(n > 200);
  CHECK(rotor_contacts > steps);          // the rotor is buried in the packing
  CHECK(w.wall_work() - W0 > 0.0);        // it works on the particles
  CHECK(torque_sum < 0.0);                // and they resist it
  CHECK(worst_power_identity <= 1e-12);
  CHECK(audit.max_ratio <= 1.0);
  CHECK(worst_balance <= audit.worst_tolerance + 1e-12);
  CHECK(contained);
  CHECK(st.max_overlap_ratio > 0.0);
  // below the overlap of a free-fall impact from the top of the fill (45 mm: 0.94 m/s,
  // δ = v √(m*/k_n) = 0.08 of a 1.5 mm radius)
  CHECK(st.max_overlap_ratio < 0.08);
}

TEST_CASE("hard case dt near its limit: a settling packing at 0.9 of the critical step stays stable") {
  // The settling scene of the energy test (200 spheres, series 1 springs, C_n 0.3, C_s 0.1, a
  // box of planes) at dt = 0.9 dt_crit instead of 0.2: the packing must still lose energy at
  // every step (within EnergyAudit's bound), keep every particle inside, and end at rest.
  const ContactParams s1{1200.0, 200.0, 0.3, 0.1, 0.2};
  const ContactParams walls{1200.0, 200.0, 0.3, 0.1, 0.4};
  WorldConfig probe;
  World p(probe, s1, walls);
  const Vec3 lo(0.0, 0.0, 0.0), hi(0.03, 0.03, 0.04);
  add_packing(p, 200, 1.5e-3, 3e-3, lo, hi, 2743.0, 3);
  p.add_wall_set(open_box(lo, hi));
  p.initialize();
  WorldConfig c;
  c.threads = 1;
  c.dt_s = 0.9 * p.time_step().dt_crit_s;
  World w(c, s1, walls);
  add_packing(w, 200, 1.5e-3, 3e-3, lo, hi, 2743.0, 3);
  w.add_wall_set(open_box(lo, hi));
  w.initialize();
  REQUIRE(w.time_step().ratio == Approx(0.9).epsilon(1e-12));
  EnergyAudit audit(w);
  const double E0 = w.energies().total();
  bool contained = true, blew_up = false;
  try {
    while (w.time_s() < 0.3) {
      w.step();
      audit.check(w);
      if (w.step_count() % 100 == 0) contained = contained && all_contained(w);
    }
  } catch (const thixodem::dem::SimulationError& e) {
    blew_up = true;
    INFO(e.what());
    CHECK_FALSE(blew_up);
  }
  const double ke = kinetic_energy(w);
  INFO("dt = " << w.dt_s() << " s, steps " << w.step_count() << ", largest rise / tolerance "
       << audit.max_ratio << " at step " << audit.worst_step << " (rise " << audit.max_rise
       << " J), energy " << E0 << " -> " << w.energies().total() << " J, KE at the end " << ke
       << " J, max overlap " << w.contact_stats().max_overlap_ratio << " r");
  CHECK_FALSE(blew_up);
  CHECK(audit.max_ratio <= 1.0);
  CHECK(contained);
  CHECK(ke < 1e-4 * (E0 - w.energies().total()));
}
