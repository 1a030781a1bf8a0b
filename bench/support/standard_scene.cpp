#include "bench/support/standard_scene.hpp"

#include <numbers>

namespace thixodem::bench {

using namespace thixodem::dem;

PackingSpec standard_packing(const StandardScene& s) {
  PackingSpec p;
  p.count = s.particles;
  p.r_min = s.r_min_m;
  p.r_max = s.r_max_m;
  p.seed = s.seed;
  p.region.shape = PackingRegion::Shape::annulus;
  p.region.axis_origin = Vec3::Zero();
  p.region.rho_min = s.fill_rho_min_m;
  p.region.rho_max = s.beaker_radius_m;
  p.region.z_min = 0.0;
  p.region.z_max = s.fill_z_max_m;
  return p;
}

WorldConfig standard_config(const StandardScene& s, int threads) {
  WorldConfig c;
  c.gravity = Vec3(0.0, 0.0, -9.81);
  c.dt_s = s.dt_s;
  c.skin_m = s.skin_m;
  c.threads = threads;
  return c;
}

void populate_standard_world(World& world, const StandardScene& s) {
  for (const PackedSphere& q : random_loose_packing(standard_packing(s)))
    world.add_particle(q.x, q.radius, s.density_kg_m3);
  world.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  world.add_wall_set(make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), s.beaker_radius_m, 0.0,
                                   s.beaker_height_m, false, false, Containment::inside));
  if (s.rotor) {
    WallSet rotor = make_cylinder("rotor", Vec3::Zero(), Vec3::UnitZ(), s.rotor_radius_m,
                                  s.rotor_z_min_m, s.rotor_z_max_m, true, true, Containment::outside);
    rotor.motion.omega_t_s = {0.0};
    rotor.motion.omega_rad_s = {s.rotor_rpm * 2.0 * std::numbers::pi / 60.0};
    world.add_wall_set(std::move(rotor));
  }
}

}  // namespace thixodem::bench
