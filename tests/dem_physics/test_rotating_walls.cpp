// A rotating cylinder (inside surface, the beaker of a viscometer) and the loads it reports.
//
// Steady case 1 — particles held still against a turning wall. A particle whose centre is at
// ρ = R − r + δ0 from the axis overlaps the surface by δ0; it is held (v = ω = 0, Holder rig),
// so the wall slides past it at ω_w R and the contact is in Coulomb slip once its spring is
// loaded (a few steps): normal force k_n δ0 (no normal motion, so no dashpot), tangential force
// on the particle f k_n δ0 along the surface velocity. On the wall, about its axis:
//     T_z = −Σ_k f k_n δ0 R  (opposite to the rotation),  F = Σ_k (k_n δ0 ê_ρ,k − f k_n δ0 ê_φ,k),
// and the power the wall puts into the particles is P = −T_z ω_w.
// Steady case 2 — a free particle co-rotating rigidly with the wall (no gravity): centre on a
// circle of radius ρ at Ω ρ, spin Ω. Its contact point moves with the wall (ρ + arm = R), so
// the contact is frictionless in the exact solution: normal force m Ω² ρ (δ = m Ω² ρ / k_n) and
// no torque; the particle stays on its circle.
#include <catch2/catch.hpp>

#include "physics_support.hpp"

using namespace dem_physics;
using thixodem::dem::Containment;
using thixodem::dem::make_cylinder;

namespace {

constexpr double rho = 2743.0, r = 2e-3, R = 0.02;
const ContactParams wall_law{1e4, 1e4, 0.3, 0.1, 0.4};

}  // namespace

TEST_CASE("rotating cylinder dragging held particles: torque opposite to rotation = sum of f k_n delta R") {
  // ring of 5 particles (uneven angles, so the net force is not zero either), one at a
  // different height; the wall turns at +2 rad/s until t = 2 ms, then at −3 rad/s
  const double angles_deg[] = {0.0, 72.0, 150.0, 200.0, 290.0};
  const double delta0 = 0.01 * r;
  for (int threads : {1, 2}) {
    WorldConfig c;
    c.gravity = Vec3(0.0, 0.0, -9.81);
    c.threads = threads;
    c.overlap_tolerance = 0.02;  // the held particles start pressed into the wall by 0.01 r
    World w(c, wall_law, wall_law);
    for (int k = 0; k < 5; ++k) {
      const double phi = angles_deg[k] * pi / 180.0;
      const double rho_c = R - r + delta0;
      w.add_particle(Vec3(rho_c * std::cos(phi), rho_c * std::sin(phi), 0.01 + 0.004 * k), r, rho);
    }
    auto cyl = make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), R, 0.0, 0.04, false, false,
                             Containment::inside);
    cyl.motion.omega_t_s = {0.0, 2e-3, 2e-3};
    cyl.motion.omega_rad_s = {2.0, 2.0, -3.0};
    w.add_wall_set(cyl);
    Holder holder;
    w.add_extension(&holder);
    w.initialize();
    for (std::uint32_t id = 0; id < 5; ++id) holder.hold(w, id);
    const double Fn = wall_law.k_n * delta0, Ft = wall_law.friction * Fn;
    auto expected_force = [&](double sign) {
      Vec3 F = Vec3::Zero();
      for (double a : angles_deg) {
        const double phi = a * pi / 180.0;
        const Vec3 e_rho(std::cos(phi), std::sin(phi), 0.0), e_phi(-std::sin(phi), std::cos(phi), 0.0);
        F += Fn * e_rho - sign * Ft * e_phi;  // on the wall: −(inward normal + drag along ω)
      }
      return F;
    };
    while (w.time_s() < 1.9e-3) w.step();
    {
      const auto& s = w.wall_state(0);
      INFO(threads << " thread(s), omega +2: T_z = " << s.torque.z() << " N m (analytic "
           << -5 * Ft * R << "), contacts " << s.contacts);
      CHECK(s.contacts == 5);
      CHECK(s.torque.z() < 0.0);  // opposite to the rotation
      CHECK(s.torque.z() == Approx(-5.0 * Ft * R).epsilon(1e-9));
      CHECK((s.force - expected_force(1.0)).norm() <= 1e-9 * 5.0 * Fn);
      CHECK(s.power == Approx(-s.torque.z() * 2.0).epsilon(1e-9));
      CHECK(s.power > 0.0);
    }
    while (w.time_s() < 4e-3) w.step();
    {
      const auto& s = w.wall_state(0);
      INFO(threads << " thread(s), omega -3: T_z = " << s.torque.z() << " N m");
      CHECK(s.torque.z() > 0.0);  // reversed with the rotation
      CHECK(s.torque.z() == Approx(5.0 * Ft * R).epsilon(1e-9));
      CHECK((s.force - expected_force(-1.0)).norm() <= 1e-9 * 5.0 * Fn);
      CHECK(s.power == Approx(-s.torque.z() * -3.0).epsilon(1e-9));
    }
    // the work is ∫ P dt: P = 5 F_t ω R in both phases once the springs have loaded
    const double W_full = 5.0 * Ft * R * (2.0 * 2e-3 + 3.0 * (w.time_s() - 2e-3));
    CHECK(w.wall_work() <= W_full * (1.0 + 1e-9));
    INFO("wall work " << w.wall_work() << " J, full-slip value " << W_full << " J");
    // less only while the springs load: at the start (f k_n δ0/k_s = 8 µm at ω_w R = 4 cm/s,
    // 0.2 ms at half force, 3 %) and at the reversal (16 µm at 6 cm/s, 0.27 ms at zero mean
    // force, 7 %): at least 0.8 of the full-slip work
    CHECK(w.wall_work() >= 0.8 * W_full);
  }
}

TEST_CASE("free particle co-rotating rigidly with a rotating cylinder: no drag torque and a steady orbit") {
  const double Omega = 20.0, rho_c = R - r;  // orbit radius; the overlap adds 7e-8 m
  const double m = mass_of(r, rho);
  const double delta = m * Omega * Omega * rho_c / wall_law.k_n;  // k_n δ = m Ω² ρ (to 4e-6)
  const double rho_eq = rho_c + delta;
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.threads = 1;
  World w(c, wall_law, wall_law);
  w.add_particle(Vec3(rho_eq, 0.0, 0.02), r, rho, Vec3(0.0, Omega * rho_eq, 0.0), Vec3(0, 0, Omega));
  auto cyl = make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), R, 0.0, 0.04, false, false,
                           Containment::inside);
  cyl.motion.omega_t_s = {0.0};
  cyl.motion.omega_rad_s = {Omega};
  w.add_wall_set(cyl);
  w.initialize();
  const double T = 2.0 * pi / Omega;  // one revolution
  double max_torque = 0.0, max_radial = 0.0, max_phase = 0.0;
  while (w.time_s() < T) {
    w.step();
    const Vec3& x = w.particles().x[0];
    max_torque = std::max(max_torque, std::abs(w.wall_state(0).torque.z()));
    max_radial = std::max(max_radial, std::abs(std::hypot(x.x(), x.y()) - rho_eq));
    const double phase = std::remainder(std::atan2(x.y(), x.x()) - Omega * w.time_s(), 2.0 * pi);
    max_phase = std::max(max_phase, std::abs(phase));
  }
  const double drag_scale = wall_law.friction * wall_law.k_n * delta * R;  // T if it slid
  INFO("max |T_z| = " << max_torque << " N m (sliding would give " << drag_scale
       << "), max radial deviation " << max_radial << " m (overlap " << delta
       << "), max phase error " << max_phase << " rad, steps " << w.step_count());
  CHECK(max_torque < 1e-3 * drag_scale);
  CHECK(max_radial < 0.1 * delta);
  CHECK(max_phase < 1e-4);
  CHECK(w.wall_state(0).contacts == 1);
}
