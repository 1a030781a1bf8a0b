#pragma once
// Helpers shared by the DEM engine tests: small worlds, momentum sums, sampling.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "dem/packing.hpp"
#include "dem/rng.hpp"
#include "dem/walls.hpp"
#include "dem/world.hpp"

namespace dem_test {

using thixodem::dem::ContactParams;
using thixodem::dem::Vec3;
using thixodem::dem::World;
using thixodem::dem::WorldConfig;

inline constexpr double pi = std::numbers::pi;
inline constexpr double rho_s1 = 2897.0;  // kg/m³, series 1 (paper §3.2)

inline double mass_of(double r, double rho = rho_s1) {
  return rho * 4.0 / 3.0 * pi * r * r * r;
}

// A seeded loose packing of `count` spheres, radii in [r_min, r_max], in the box |x|, |y| <=
// half_width, 0 <= z <= height (m).
inline thixodem::dem::PackingSpec box_packing(std::size_t count, double r_min, double r_max,
                                              std::uint64_t seed, double half_width, double height) {
  thixodem::dem::PackingSpec spec;
  spec.count = count;
  spec.r_min = r_min;
  spec.r_max = r_max;
  spec.seed = seed;
  spec.region.box_min = Vec3(-half_width, -half_width, 0.0);
  spec.region.box_max = Vec3(half_width, half_width, height);
  return spec;
}

// 150 spheres packed loosely in a 30 mm cube, random velocities and spins, no gravity, no walls.
inline void add_cloud(World& w, std::uint64_t seed) {
  thixodem::dem::PackingSpec spec;
  spec.count = 150;
  spec.r_min = 1.5e-3;
  spec.r_max = 3.0e-3;
  spec.seed = seed;
  spec.region.box_min = Vec3::Constant(-0.015);
  spec.region.box_max = Vec3::Constant(0.015);
  thixodem::dem::Rng rng(seed + 7);
  for (const auto& s : thixodem::dem::random_loose_packing(spec)) {
    const Vec3 v(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
    const Vec3 om(rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50));
    w.add_particle(s.x, s.radius, rho_s1, v - 0.5 * s.x.norm() * Vec3::UnitX(), om);
  }
}

// The floor z = 0 and four side planes at |x|, |y| = half_width facing inwards.
inline void add_box_walls(World& w, double half_width) {
  w.add_wall_set(thixodem::dem::make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  for (int k = 0; k < 4; ++k) {
    const double a = k * pi / 2;
    const Vec3 normal(-std::cos(a), -std::sin(a), 0.0);
    w.add_wall_set(thixodem::dem::make_plane("side" + std::to_string(k), -half_width * normal, normal));
  }
}

// No gravity, explicit domain, one thread unless asked; the cost balance of the thread ranges
// (the determinism tests compare repeated multi-thread runs bit for bit).
inline WorldConfig quiet_config(double dt, Vec3 lo = Vec3::Constant(-0.1), Vec3 hi = Vec3::Constant(0.1),
                                int threads = 1) {
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.dt_s = dt;
  c.threads = threads;
  c.balance = thixodem::dem::RangeBalance::cost;
  c.domain_min = lo;
  c.domain_max = hi;
  return c;
}

// As quiet_config, with gravity g.
inline WorldConfig gravity_config(double dt, const Vec3& g, Vec3 lo, Vec3 hi) {
  WorldConfig c = quiet_config(dt, lo, hi);
  c.gravity = g;
  return c;
}

// E − W, the total energy less the walls' work on the particles, over `blocks` × `per_block`
// steps: its value at the end and its largest rise from one block to the next (a passive system
// only loses it; Verlet's bounded error is the tolerance). `after_block` runs after each block.
struct EnergyWatch {
  double final_J = 0.0;
  double max_rise_J = 0.0;
};
inline EnergyWatch advance_watching_energy(World& w, int blocks, std::uint64_t per_block,
                                           const std::function<void()>& after_block = {}) {
  EnergyWatch e;
  e.final_J = w.energies().total() - w.wall_work();
  for (int b = 0; b < blocks; ++b) {
    w.advance(per_block);
    const double now = w.energies().total() - w.wall_work();
    e.max_rise_J = std::max(e.max_rise_J, now - e.final_J);
    e.final_J = now;
    if (after_block) after_block();
  }
  return e;
}

inline Vec3 total_momentum(const World& w) {
  Vec3 p = Vec3::Zero();
  const auto& P = w.particles();
  for (std::size_t i = 0; i < P.size(); ++i) p += P.mass[i] * P.v[i];
  return p;
}

// The angular momentum the kick-drift-kick scheme conserves exactly when contact torques
// balance: Σ x_n × m v(n+½) + I ω(n+½), with the half-step velocities rebuilt from the stored
// loads, v(n+½) = v(n) + ½Δt F(n)/m.
inline Vec3 staggered_angular_momentum(const World& w) {
  Vec3 L = Vec3::Zero();
  const auto& P = w.particles();
  const double h = 0.5 * w.dt_s();
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Vec3 v = P.v[i] + h * P.inv_mass[i] * P.force[i];
    const Vec3 om = P.omega[i] + h * P.inv_inertia[i] * P.torque[i];
    L += P.mass[i] * P.x[i].cross(v) + om / P.inv_inertia[i];
  }
  return L;
}

// Runs until pred() or max_steps; returns the number of steps taken.
inline std::uint64_t run_until(World& w, std::uint64_t max_steps, const std::function<bool()>& pred) {
  std::uint64_t k = 0;
  while (k < max_steps && !pred()) {
    w.step();
    ++k;
  }
  return k;
}

}  // namespace dem_test
