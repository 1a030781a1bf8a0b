#pragma once
// The standard benchmark scene of the project (shared/notes/bench-scene.md) and its rotor
// variant, as code: `thixodem bench dem`, the peer decks' data file (bench/peers/) and
// scenes/dem/settle.toml / rotor.toml all describe exactly this. A benchmark and test helper
// (library thixodem_bench_support), not part of the engine.
//
//   5903 spheres, radii uniform in [1.5, 3.0] mm (seed 20240611), density 2897 kg/m³;
//   beaker: floor z = 0, inner radius 50 mm, 160 mm tall;
//   initial state: random sequential addition, no overlaps, zero velocity, in the annulus
//   13.2 mm ≤ ρ ≤ 50 mm, 0 ≤ z ≤ 159 mm (whole spheres inside; solid fraction ≈ 0.27);
//   contacts (particles and walls alike): k_n = 1200 N/m, k_s = 200 N/m, friction 0.2,
//   C_n = 0.28 (restitution ≈ 0.4 for the textbook overlap-based formula), C_s = 0;
//   gravity 9.81 m/s², Δt = 1e-4 s, 20 000 steps, Verlet skin 1 mm.
//   Rotor variant: a closed cylinder of radius 10 mm, z = 5..160 mm, turning about z at 10 rpm.
#include <cstdint>

#include "dem/packing.hpp"
#include "dem/world.hpp"

namespace thixodem::bench {

struct StandardScene {
  std::size_t particles = 5903;
  double r_min_m = 1.5e-3, r_max_m = 3.0e-3;
  double density_kg_m3 = 2897.0;
  std::uint64_t seed = 20240611;
  double beaker_radius_m = 0.050, beaker_height_m = 0.160;
  double fill_rho_min_m = 0.0132, fill_z_max_m = 0.159;
  dem::ContactParams contact{1200.0, 200.0, 0.28, 0.0, 0.2};
  double dt_s = 1e-4;
  std::uint64_t steps = 20000;
  double skin_m = 1e-3;
  bool rotor = false;
  double rotor_radius_m = 0.010, rotor_z_min_m = 0.005, rotor_z_max_m = 0.160;
  double rotor_rpm = 10.0;
};

dem::PackingSpec standard_packing(const StandardScene& s);
// A world ready for initialize(): particles from standard_packing, beaker (+ rotor).
void populate_standard_world(dem::World& world, const StandardScene& s);
dem::WorldConfig standard_config(const StandardScene& s, int threads);

}  // namespace thixodem::bench
