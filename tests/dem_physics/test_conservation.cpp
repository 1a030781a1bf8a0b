// Conservation and dissipation in many-particle runs, and determinism.
//  * A closed cloud (no gravity, no walls): every contact force acts equally and oppositely on
//    the pair and the contact torques are (arm n) × F on each side, so Σ m v and
//    Σ (m x × v + I ω) about any point are invariants; velocity Verlet preserves both exactly
//    (the kicks add Δt/2 Σ F = 0 and Δt/2 Σ (x × F + T) = 0 at fixed x, the drift adds
//    Δt v × v = 0), so the only drift is floating-point rounding.
//  * A settling packing under gravity in a box: dE/dt = −(dashpot and slip dissipation) ≤ 0
//    with E = kinetic + gravitational + elastic (contact springs) and static walls; the
//    discrete E of the scheme is not exactly a Lyapunov function (contacts start between
//    steps, the energy error oscillates at O((ω Δt)²)), so a step may raise it by the bound
//    EnergyAudit derives (physics_support.hpp) and no more.
//  * Determinism: a run is a pure function of its input for a fixed thread count; 1 and 2
//    threads differ only by the order of floating-point sums.
#include <catch2/catch.hpp>

#include "dem/rng.hpp"
#include "physics_support.hpp"

using namespace dem_physics;

namespace {

constexpr double rho = 2743.0;

// The series 1 contact springs (Table 3), C_n = 0.3, C_s = 0.1 (Table 4), friction 0.2; walls
// the same springs with the wall friction 0.4 (Table 3's wall springs are a hard case, below).
const ContactParams particle_law{1200.0, 200.0, 0.3, 0.1, 0.2};
const ContactParams wall_law{1200.0, 200.0, 0.3, 0.1, 0.4};

}  // namespace

TEST_CASE("closed cloud without gravity or walls: linear and angular momentum conserved to rounding") {
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.threads = 1;
  c.reorder_interval_steps = 100;
  World w(c, particle_law, wall_law);
  // 150 spheres in a 30 mm cube far from the origin (so the orbital part of L is large), moving
  // towards the cube's centre plus a random part, spinning at random
  const Vec3 lo(0.05, -0.04, 0.02), hi = lo + Vec3::Constant(0.03), centre = 0.5 * (lo + hi);
  add_packing(w, 150, 1.5e-3, 3e-3, lo, hi, rho, 7);
  thixodem::dem::Rng rng(11);
  Particles& p = w.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[i] = -10.0 * (p.x[i] - centre) + 0.1 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    p.omega[i] = 200.0 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  }
  w.initialize();
  const Momenta m0 = momenta(w);
  const double E0 = w.energies().total();
  std::uint64_t contact_steps = 0;
  double dP = 0.0, dL = 0.0;
  for (int s = 0; s < 800; ++s) {
    w.step();
    contact_steps += w.contact_stats().particle_particle;
    const Momenta m = momenta(w);
    dP = std::max(dP, (m.P - m0.P).norm() / m0.P_scale);
    dL = std::max(dL, (m.L - m0.L).norm() / m0.L_scale);
  }
  const double E1 = w.energies().total();
  INFO("contact-steps " << contact_steps << ", energy " << E0 << " -> " << E1 << " J, |dP|/P_scale = "
       << dP << ", |dL|/L_scale = " << dL << ", rebuilds " << w.rebuild_count() << ", reorders "
       << w.reorder_count());
  CHECK(contact_steps > 10000);  // a dense collisional run (~20 contacts per step), not free flight
  CHECK(E1 < 0.7 * E0);          // and a dissipative one
  CHECK(w.reorder_count() >= 2); // the renumbering does not break the bookkeeping
  CHECK(dP < 1e-13);
  CHECK(dL < 1e-13);
}

TEST_CASE("settling packing in a box: total energy never grows and ends at rest") {
  WorldConfig c;
  c.threads = 1;
  World w(c, particle_law, wall_law);
  const Vec3 lo(0.0, 0.0, 0.0), hi(0.03, 0.03, 0.04);
  add_packing(w, 200, 1.5e-3, 3e-3, lo, hi, rho, 3);
  w.add_wall_set(open_box(lo, hi));
  w.initialize();
  const auto e0 = w.energies();
  EnergyAudit audit(w);
  double E_min = e0.total(), max_elastic = 0.0;
  const double T = 0.3;
  while (w.time_s() < T) {
    w.step();
    audit.check(w);
    const auto e = w.energies();
    max_elastic = std::max(max_elastic, e.elastic);
    E_min = std::min(E_min, e.total());
  }
  const auto e1 = w.energies();
  const double dissipated = e0.total() - e1.total();
  const double ke = e1.kinetic_translational + e1.kinetic_rotational;
  INFO("E0 = " << e0.total() << " J, E_end = " << e1.total() << " J, dissipated " << dissipated
       << " J, largest one-step rise " << audit.max_rise << " J = " << audit.max_ratio
       << " of its tolerance (step " << audit.worst_step << "), largest elastic energy "
       << max_elastic << " J, KE at the end " << ke << " J, dt = " << w.dt_s() << " s");
  CHECK(dissipated > 0.0);
  CHECK(audit.max_ratio <= 1.0);  // EnergyAudit: no step adds more than the scheme may
  CHECK(e1.total() - E_min <= 1e-4 * dissipated);  // ends at its minimum
  CHECK(ke <= 1e-4 * dissipated);                   // kinetic → ~0
  for (std::size_t i = 0; i < w.particles().size(); ++i) CHECK(w.contained(i));
}

namespace {

// A dense packing: 320 equal spheres (r = 2 mm) in face-centred cubic order (4 × 4 × 5 cells),
// neighbours overlapping by 4e-4 r, so every particle starts with up to 12 loaded contacts,
// in a closed box that they touch; random velocities of 0.1 m/s, gravity on; renumbered every
// 50 steps. Particles are added in a shuffled order so the first renumbering is not trivial.
void dense_packing(World& w) {
  const double r = 2e-3, d = 2.0 * r * (1.0 - 2e-4), a = d * std::sqrt(2.0);
  const Vec3 basis[4] = {Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
  std::vector<Vec3> x;
  const int nx = 4, ny = 4, nz = 5;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const Vec3& b : basis) x.push_back(Vec3::Constant(r) + a * (Vec3(i, j, k) + b));
  thixodem::dem::Rng rng(99);
  for (std::size_t k = x.size() - 1; k > 0; --k)  // Fisher–Yates with the seeded generator
    std::swap(x[k], x[static_cast<std::size_t>(rng.uniform() * static_cast<double>(k + 1))]);
  Vec3 hi = Vec3::Zero();
  for (const Vec3& xi : x) hi = hi.cwiseMax(xi + Vec3::Constant(r));
  for (const Vec3& xi : x)
    w.add_particle(xi, r, rho, 0.1 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
  auto box = open_box(Vec3::Zero(), hi);
  box.planes.push_back({hi, -Vec3::UnitZ()});  // lid
  w.add_wall_set(box);
}

WorldConfig dense_config(int threads,
                         thixodem::dem::RangeBalance balance = thixodem::dem::RangeBalance::cost) {
  WorldConfig c;
  c.threads = threads;
  c.reorder_interval_steps = 50;
  c.balance = balance;  // cost: a pure function of the input for a given thread count
  return c;
}

}  // namespace

TEST_CASE("determinism: the same dense run twice is bit-identical on one thread and on two") {
  for (int threads : {1, 2}) {
    World a(dense_config(threads), particle_law, wall_law), b(dense_config(threads), particle_law, wall_law);
    dense_packing(a);
    dense_packing(b);
    a.initialize();
    b.initialize();
    a.advance(400);
    b.advance(400);
    INFO(threads << " thread(s): contacts " << a.contact_stats().particle_particle << ", reorders "
         << a.reorder_count());
    CHECK(a.threads() == threads);
    CHECK(a.contact_stats().particle_particle > 1000);
    CHECK(a.reorder_count() >= 1);  // the shuffled start is renumbered
    CHECK(bit_identical(a, b));
    CHECK(std::memcmp(&a.wall_state(0).force, &b.wall_state(0).force, sizeof(Vec3)) == 0);
    CHECK(a.energies().total() == b.energies().total());
  }
}

TEST_CASE("determinism: 1 and 2 threads agree to rounding on a dense run") {
  World a(dense_config(1), particle_law, wall_law), b(dense_config(2), particle_law, wall_law);
  dense_packing(a);
  dense_packing(b);
  a.initialize();
  b.initialize();
  const double r_min = 2e-3;
  for (int s = 0; s < 400; ++s) {
    a.step();
    b.step();
  }
  const double dx = max_position_difference(a, b);
  double dv = 0.0;
  for (std::uint32_t id = 0; id < a.particles().size(); ++id)
    dv = std::max(dv, (a.particles().v[a.index_of(id)] - b.particles().v[b.index_of(id)]).norm());
  INFO("max |x1 - x2| = " << dx << " m (" << dx / r_min << " r_min), max |v1 - v2| = " << dv
       << " m/s, contacts " << a.contact_stats().particle_particle);
  CHECK(b.threads() == 2);
  CHECK(dx <= 1e-12 * r_min);
  CHECK(dv <= 1e-9);
  CHECK(a.energies().total() == Approx(b.energies().total()).epsilon(1e-12));
  CHECK((a.wall_state(0).force - b.wall_state(0).force).norm() <=
        1e-9 * a.wall_state(0).force.norm());
}
