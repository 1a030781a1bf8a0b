#pragma once
// Particle generation: a seeded random loose packing without overlaps (random sequential
// addition, RSA), then — in the scene — settling under gravity. RSA places spheres one at a
// time at uniformly random positions, rejecting any that overlaps one already placed; it jams
// near a solid fraction of 0.38 for equal spheres, so a "loose" fill (the benchmark's 0.27)
// needs few attempts. Radii are uniform in [r_min, r_max], drawn before the positions (so the
// radius set does not depend on the region) and placed largest first (small spheres fill the
// gaps; placing a large sphere late is what jams RSA). Particle k of the result is the k-th
// placed, i.e. radii come out in descending order.
// Reproducible: the same spec gives the same spheres everywhere (dem/rng.hpp).
#include <cstdint>
#include <vector>

#include "dem/vec3.hpp"

namespace thixodem::dem {

// The volume the spheres must lie in entirely (every centre is inset by its radius).
struct PackingRegion {
  enum class Shape { box, annulus };  // annulus: rho_min = 0 gives a full cylinder
  Shape shape = Shape::box;
  Vec3 box_min = Vec3::Zero(), box_max = Vec3::Zero();  // box
  Vec3 axis_origin = Vec3::Zero();                       // annulus about +z through axis_origin
  double rho_min = 0.0, rho_max = 0.0, z_min = 0.0, z_max = 0.0;  // z relative to axis_origin
};

struct PackingSpec {
  std::size_t count = 0;
  double r_min = 0.0, r_max = 0.0;  // m, radii uniform in [r_min, r_max]
  std::uint64_t seed = 1;
  PackingRegion region;
  double clearance = 0.0;  // extra gap kept between spheres, m
  std::size_t attempts_per_particle = 20000;
};

struct PackedSphere {
  Vec3 x;
  double radius;
};

// Throws SetupError when the spec is invalid or a sphere cannot be placed (region too small or
// too full), naming how many were placed and the solid fraction reached.
std::vector<PackedSphere> random_loose_packing(const PackingSpec& spec);

// Volume of the region (for solid fractions), m³.
double region_volume(const PackingRegion& region);

}  // namespace thixodem::dem
