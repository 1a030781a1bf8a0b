#pragma once
// Shared set-up for the engine-level bond and clump tests: small worlds, a kinematic driver (a
// "test rig" that prescribes the motion of chosen particles), a forwarding extension (so a test
// can swap the object behind a hook, e.g. for a restore), momentum sums, and a settled pile.
#include <cstdint>
#include <cstring>
#include <algorithm>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include "bench/support/bonding.hpp"
#include "dem/bond_network.hpp"
#include "dem/clump_system.hpp"
#include "dem/packing.hpp"
#include "dem/world.hpp"

// The helper that bonds every touching pair, for the tests that build a bonded bed.
using thixodem::bench::bond_all_touching_pairs;

namespace engine_test {

using thixodem::dem::ContactParams;
using thixodem::dem::Particles;
using thixodem::dem::StepExtension;
using thixodem::dem::Vec3;
using thixodem::dem::World;
using thixodem::dem::WorldConfig;

// The standard scene's contact (bench/support/standard_scene.hpp): k_n 1200, k_s 200 N/m, C_n 0.28,
// C_s 0, friction 0.2.
inline ContactParams bench_contact() { return ContactParams{1200.0, 200.0, 0.28, 0.0, 0.2}; }

inline WorldConfig quiet_config(double dt_s, int threads = 1) {
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.dt_s = dt_s;
  c.skin_m = 5e-4;
  c.threads = threads;
  return c;
}

inline double sphere_mass(double r, double rho = 2897.0) {
  return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

// Prescribes x, v, ω of chosen particles in after_drift (after the engine and any extension
// registered before it have moved them): x = x_start + v (t − t_start). The half-step velocity
// that the bond and contact laws read is then exactly v.
class KinematicDriver final : public StepExtension {
 public:
  struct Motion {
    std::uint32_t id;
    Vec3 x_start, v, omega;
    double t_start;
  };
  // Drive particle `id` from its current position with velocity v from now on.
  void drive(const World& w, std::uint32_t id, const Vec3& v, const Vec3& omega = Vec3::Zero()) {
    const std::uint32_t i = w.index_of(id);
    for (Motion& m : motions_)
      if (m.id == id) {
        m = {id, w.particles().x[i], v, omega, w.time_s()};
        return;
      }
    motions_.push_back({id, w.particles().x[i], v, omega, w.time_s()});
  }
  void after_drift(World& w) override {
    Particles& p = w.particles();
    for (const Motion& m : motions_) {
      const std::uint32_t i = w.index_of(m.id);
      p.x[i] = m.x_start + (w.time_s() - m.t_start) * m.v;
      p.v[i] = m.v;
      p.omega[i] = m.omega;
    }
  }

 private:
  std::vector<Motion> motions_;
};

// Forwards every hook to `target` (which may be replaced between steps).
class Forwarder final : public StepExtension {
 public:
  StepExtension* target = nullptr;
  double critical_time_step(const World& w) const override { return target->critical_time_step(w); }
  void on_reorder(std::span<const std::uint32_t> old_index) override { target->on_reorder(old_index); }
  void after_drift(World& w) override { target->after_drift(w); }
  void add_forces(World& w, thixodem::dem::ForceBuffers& b) override { target->add_forces(w, b); }
  void after_kick(World& w) override { target->after_kick(w); }
  void end_of_step(World& w) override { target->end_of_step(w); }
};

// Total linear momentum Σ m v and angular momentum about the origin Σ (m x × v + I ω) of all
// particles. Clump members carry the rigid-body v and ω and their own mass and sphere inertia,
// so the sums include the clumps exactly (docs/BONDS_CLUMPS.md §2.1).
struct Momenta {
  Vec3 P = Vec3::Zero();
  Vec3 L = Vec3::Zero();
};
inline Momenta momenta(const World& w) {
  const Particles& p = w.particles();
  Momenta m;
  for (std::size_t i = 0; i < p.size(); ++i) {
    m.P += p.mass[i] * p.v[i];
    m.L += p.mass[i] * p.x[i].cross(p.v[i]) + p.omega[i] / p.inv_inertia[i];
  }
  return m;
}

// A pile of `count` spheres (radii 1.5–2.5 mm, seed) settled under gravity in a 30 × 30 mm box
// (floor z = 0 and four side planes, the +x side named "piston"); `settle_steps` at dt = 5e-5 s.
inline void add_box_pile(World& w, std::size_t count, std::uint64_t seed) {
  thixodem::dem::PackingSpec s;
  s.count = count;
  s.r_min = 1.5e-3;
  s.r_max = 2.5e-3;
  s.seed = seed;
  s.region.shape = thixodem::dem::PackingRegion::Shape::box;
  s.region.box_min = Vec3(0.0, 0.0, 0.0);
  s.region.box_max = Vec3(0.03, 0.03, 0.06);
  for (const auto& q : thixodem::dem::random_loose_packing(s)) w.add_particle(q.x, q.radius, 2897.0);
  using thixodem::dem::make_plane;
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.add_wall_set(make_plane("x0", Vec3::Zero(), Vec3::UnitX()));
  w.add_wall_set(make_plane("piston", Vec3(0.03, 0.0, 0.0), -Vec3::UnitX()));
  w.add_wall_set(make_plane("y0", Vec3::Zero(), Vec3::UnitY()));
  w.add_wall_set(make_plane("y1", Vec3(0.0, 0.03, 0.0), -Vec3::UnitY()));
}

// A block of nx × ny × nz equal spheres (r = 2 mm) in simple cubic order, touching (overlap
// 2e-7 m) and resting on the floor, with random velocities of ~`v_random` m/s (seeded) — no
// settling needed. Walls: floor, x0 (0.1 mm from the block), "piston" (the +x side, 0.1 mm
// away), y0, y1. Particles are added in a shuffled order.
inline void add_lattice_block(World& w, int nx, int ny, int nz, double v_random, std::uint32_t seed) {
  const double r = 2e-3, s = 2.0 * r - 2e-7, gap = 1e-4;
  std::vector<Vec3> x;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) x.push_back(Vec3(r + i * s, r + j * s, r - 1e-7 + k * s));
  std::mt19937 rng(seed);
  std::shuffle(x.begin(), x.end(), rng);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Vec3& xi : x) w.add_particle(xi, r, 2897.0, v_random * Vec3(u(rng), u(rng), u(rng)));
  using thixodem::dem::make_plane;
  const double X = 2.0 * r + (nx - 1) * s, Y = 2.0 * r + (ny - 1) * s;
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.add_wall_set(make_plane("x0", Vec3(-gap, 0.0, 0.0), Vec3::UnitX()));
  w.add_wall_set(make_plane("piston", Vec3(X + gap, 0.0, 0.0), -Vec3::UnitX()));
  w.add_wall_set(make_plane("y0", Vec3(0.0, -gap, 0.0), Vec3::UnitY()));
  w.add_wall_set(make_plane("y1", Vec3(0.0, Y + gap, 0.0), -Vec3::UnitY()));
}

inline WorldConfig pile_config(int threads) {
  WorldConfig c;
  c.gravity = Vec3(0.0, 0.0, -9.81);
  c.dt_s = 5e-5;
  c.skin_m = 5e-4;
  c.threads = threads;
  c.reorder_interval_steps = 100;  // renumber often: exercises on_reorder
  c.balance = thixodem::dem::RangeBalance::cost;  // repeats bit-identical on any thread count (the replay tests)
  return c;
}

template <class T>
bool bit_equal(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

}  // namespace engine_test
