#include "driver/flowtable_sample.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "dem/errors.hpp"
#include "dem/packing.hpp"
#include "dem/walls.hpp"
#include "io/input_error.hpp"

namespace thixodem::driver {
namespace {

// Expected volume of one sphere of radius uniform in [a, b]: (4/3)π E[r³], E[r³] = (b⁴ − a⁴)/(4(b − a)).
double mean_sphere_volume(double a, double b) {
  const double r3 = b > a ? (std::pow(b, 4) - std::pow(a, 4)) / (4.0 * (b - a)) : a * a * a;
  return 4.0 / 3.0 * std::numbers::pi * r3;
}

double frustum_volume(double r0, double r1, double h) {
  return std::numbers::pi * h / 3.0 * (r0 * r0 + r0 * r1 + r1 * r1);
}

struct Slab {
  double rho, z0, z1;
  std::size_t capacity;  // particles at the fill fraction
};

// The horizontal slabs of the cone's fill: cylinders of the cone's radius at each slab's top,
// less a clearance; each holds its volume × the fill fraction.
std::vector<Slab> cone_slabs(const io::CoupledScene& s) {
  const double r_max = s.sample.r_max_m, clearance = 0.05 * s.sample.r_min_m;
  const double v_mean = mean_sphere_volume(s.sample.r_min_m, r_max);
  const double rb = 0.5 * s.cone.bottom_diameter_m, rt = 0.5 * s.cone.top_diameter_m, h = s.cone.height_m;
  const int n = std::max(1, static_cast<int>(std::floor(h / (3.0 * r_max))));
  const double dz = h / n;
  std::vector<Slab> slabs;
  for (int k = 0; k < n; ++k) {
    Slab b;
    b.z0 = k * dz + clearance;
    b.z1 = (k + 1) * dz - clearance;
    b.rho = rb + (rt - rb) * (k + 1) * dz / h - clearance;
    b.capacity = static_cast<std::size_t>(
        std::floor(s.sample.fill_solid_fraction * std::numbers::pi * b.rho * b.rho * (b.z1 - b.z0) / v_mean));
    slabs.push_back(b);
  }
  return slabs;
}

}  // namespace

FlowTableGeometry flowtable_geometry(const io::CoupledScene& s) {
  FlowTableGeometry g;
  g.cone_bottom_radius_m = 0.5 * s.cone.bottom_diameter_m;
  g.cone_top_radius_m = 0.5 * s.cone.top_diameter_m;
  g.cone_height_m = s.cone.height_m;
  g.table_radius_m = 0.5 * s.table.diameter_m;
  g.solid_volume_m3 = static_cast<double>(s.sample.particles) *
                      mean_sphere_volume(s.sample.r_min_m, s.sample.r_max_m);
  g.cone_volume_m3 = frustum_volume(g.cone_bottom_radius_m, g.cone_top_radius_m, g.cone_height_m);
  // the collar holds, at the fill fraction, what the cone's slabs do not (none: no collar)
  std::size_t in_cone = 0;
  for (const Slab& b : cone_slabs(s)) in_cone += b.capacity;
  const double clearance = 0.05 * s.sample.r_min_m;
  const double rho = g.cone_top_radius_m - clearance;
  if (s.sample.particles > in_cone) {
    const double v = static_cast<double>(s.sample.particles - in_cone) *
                     mean_sphere_volume(s.sample.r_min_m, s.sample.r_max_m) / s.sample.fill_solid_fraction;
    // a particle diameter to spare, and at least the slab height the packing needs
    g.collar_height_m = std::max(v / (std::numbers::pi * rho * rho) + 2.0 * s.sample.r_max_m,
                                 3.0 * s.sample.r_max_m) + 2.0 * clearance;
  }
  g.fill_top_m = g.cone_height_m + g.collar_height_m;
  const double lift = s.cone.lift_height_m > 0.0 ? s.cone.lift_height_m : g.fill_top_m + 2.0 * s.sample.r_max_m;
  g.domain_top_m = g.fill_top_m + lift + 2.0 * s.sample.r_max_m;
  return g;
}

std::unique_ptr<dem::World> build_flowtable_world(const io::CoupledScene& s, FlowTableGeometry& g) {
  g = flowtable_geometry(s);
  dem::WorldConfig c;
  const double S = s.dem.density_scale;
  c.gravity = dem::Vec3(0.0, 0.0, -9.81 / S);
  c.dt_safety = s.dem.dt_safety;
  c.skin_m = s.dem.skin_m;
  c.threads = s.threads;
  c.balance = s.balance;
  const double R = g.table_radius_m;
  const double margin = 2.0 * s.sample.r_max_m;
  c.domain_min = dem::Vec3(-R - margin, -R - margin, -margin);
  c.domain_max = dem::Vec3(R + margin, R + margin, g.domain_top_m);
  auto world = std::make_unique<dem::World>(c, s.particle_contact, s.wall_contact);

  // the slabs of the cone (driver/flowtable_sample.hpp), each filled to its capacity in turn,
  // then the collar with the rest
  const double clearance = 0.05 * s.sample.r_min_m;
  std::size_t left = s.sample.particles;
  std::uint64_t part = 0;
  auto fill = [&](std::size_t count, double rho, double z0, double z1) {
    if (count == 0) return;
    dem::PackingSpec spec;
    spec.count = count;
    spec.r_min = s.sample.r_min_m;
    spec.r_max = s.sample.r_max_m;
    spec.seed = s.seed * 64 + part++;
    spec.region.shape = dem::PackingRegion::Shape::annulus;
    spec.region.axis_origin = dem::Vec3::Zero();
    spec.region.rho_min = 0.0;
    spec.region.rho_max = rho;
    spec.region.z_min = z0;
    spec.region.z_max = z1;
    try {
      for (const dem::PackedSphere& p : dem::random_loose_packing(spec))
        world->add_particle(p.x, p.radius, s.sample.density_kg_per_m3 * S);
    } catch (const dem::SetupError& e) {
      throw io::InputError(s.source_name, std::nullopt, "sample",
                           std::string("the loose fill of the cone does not fit (") + e.what() +
                               "); expected a lower sample.fill_solid_fraction or fewer particles");
    }
    left -= count;
  };
  for (const Slab& b : cone_slabs(s)) fill(std::min(left, b.capacity), b.rho, b.z0, b.z1);
  fill(left, g.cone_top_radius_m - clearance, g.cone_height_m + clearance, g.fill_top_m - clearance);

  world->add_wall_set(dem::make_plane(table_wall, dem::Vec3::Zero(), dem::Vec3::UnitZ()));
  dem::WallSet cone = dem::make_cone(cone_wall, dem::Vec3::Zero(), dem::Vec3::UnitZ(),
                                     g.cone_bottom_radius_m, g.cone_top_radius_m, 0.0, g.cone_height_m);
  cone.profile.push_back({g.cone_top_radius_m, g.cone_height_m, g.cone_top_radius_m, g.fill_top_m});
  world->add_wall_set(std::move(cone));
  world->add_wall_set(dem::make_cylinder(rim_wall, dem::Vec3::Zero(), dem::Vec3::UnitZ(), R, 0.0,
                                         4.0 * s.sample.r_max_m, false, false, dem::Containment::none));
  return world;
}

std::unique_ptr<FlowTableAssembly> assemble_flowtable(
    const io::CoupledScene& s, const std::function<SettleResult(dem::World&)>& settle_or_restore,
    const CoupledSampleOptions& options) {
  auto a = std::make_unique<FlowTableAssembly>();
  a->world = build_flowtable_world(s, a->geometry);
  initialize_sample(*a->world, s);
  a->walls.cone = *a->world->find_wall_set(cone_wall);
  a->walls.table = *a->world->find_wall_set(table_wall);
  a->walls.rim = *a->world->find_wall_set(rim_wall);
  a->settling = settle_or_restore(*a->world);
  a->coupling = attach_coupling(*a->world, s, options);
  return a;
}

}  // namespace thixodem::driver
