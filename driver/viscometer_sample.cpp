#include "driver/viscometer_sample.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <functional>
#include <string>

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

}  // namespace

ViscometerGeometry viscometer_geometry(const io::CoupledScene& s) {
  ViscometerGeometry g;
  g.beaker_radius_m = 0.5 * s.beaker.inner_diameter_m;
  g.rotor_radius_m = 0.5 * s.rotor.diameter_m;
  g.rotor_thickness_m = s.rotor.thickness_m;
  g.solid_volume_m3 = static_cast<double>(s.sample.particles) *
                      mean_sphere_volume(s.sample.r_min_m, s.sample.r_max_m);
  const double area = std::numbers::pi * g.beaker_radius_m * g.beaker_radius_m;
  g.expected_surface_m = g.solid_volume_m3 / (expected_settled_solid_fraction * area);
  g.disc_z_m = g.expected_surface_m - s.rotor.immersion_m;
  // the loose fill: below the disc and above it, at the fill fraction overall
  const double fill_volume = g.solid_volume_m3 / s.sample.fill_solid_fraction;
  const double below = std::max(0.0, g.disc_z_m - 0.5 * g.rotor_thickness_m) * area;
  g.fill_top_m = g.disc_z_m + 0.5 * g.rotor_thickness_m + std::max(0.0, fill_volume - below) / area;
  g.beaker_height_m = g.fill_top_m + 4.0 * s.sample.r_max_m;
  return g;
}

std::unique_ptr<dem::World> build_viscometer_world(const io::CoupledScene& s, ViscometerGeometry& g) {
  g = viscometer_geometry(s);
  if (g.disc_z_m - 0.5 * g.rotor_thickness_m < 2.0 * s.sample.r_max_m)
    throw io::InputError(s.source_name, std::nullopt, "rotor.immersion_mm",
                         "the disc would sit less than a particle diameter above the floor: the "
                         "bed of " + std::to_string(s.sample.particles) + " particles is expected " +
                             std::to_string(g.expected_surface_m * 1e3) +
                             " mm high; expected an immersion below " +
                             std::to_string((g.expected_surface_m - 2.0 * s.sample.r_max_m -
                                             0.5 * g.rotor_thickness_m) * 1e3) + " mm");
  if (g.disc_z_m + 0.5 * g.rotor_thickness_m > g.expected_surface_m)
    throw io::InputError(s.source_name, std::nullopt, "rotor.immersion_mm",
                         "expected an immersion of at least half the disc thickness (the disc must "
                         "be below the surface)");

  dem::WorldConfig c;
  const double S = s.dem.density_scale;
  c.gravity = dem::Vec3(0.0, 0.0, -9.81 / S);
  c.dt_safety = s.dem.dt_safety;
  c.skin_m = s.dem.skin_m;
  c.threads = s.threads;
  c.balance = s.balance;
  auto world = std::make_unique<dem::World>(c, s.particle_contact, s.wall_contact);

  // fill: the full cylinder below the disc and above it (ids: below first, then above)
  const double clearance = 0.05 * s.sample.r_min_m;
  const double z_below = g.disc_z_m - 0.5 * g.rotor_thickness_m - clearance;
  const double z_above = g.disc_z_m + 0.5 * g.rotor_thickness_m + clearance;
  const double h_below = std::max(0.0, z_below), h_above = std::max(0.0, g.fill_top_m - z_above);
  const auto n_below = static_cast<std::size_t>(
      std::llround(static_cast<double>(s.sample.particles) * h_below / (h_below + h_above)));
  const std::size_t counts[2] = {n_below, s.sample.particles - n_below};
  const double z_lo[2] = {0.0, z_above}, z_hi[2] = {z_below, g.fill_top_m};
  for (int k = 0; k < 2; ++k) {
    if (counts[k] == 0) continue;
    dem::PackingSpec spec;
    spec.count = counts[k];
    spec.r_min = s.sample.r_min_m;
    spec.r_max = s.sample.r_max_m;
    spec.seed = s.seed * 2 + static_cast<std::uint64_t>(k);
    spec.region.shape = dem::PackingRegion::Shape::annulus;
    spec.region.axis_origin = dem::Vec3::Zero();
    spec.region.rho_min = 0.0;
    spec.region.rho_max = g.beaker_radius_m;
    spec.region.z_min = z_lo[k];
    spec.region.z_max = z_hi[k];
    try {
      for (const dem::PackedSphere& p : dem::random_loose_packing(spec))
        world->add_particle(p.x, p.radius, s.sample.density_kg_per_m3 * S);
    } catch (const dem::SetupError& e) {
      throw io::InputError(s.source_name, std::nullopt, "sample",
                           std::string("the loose fill of the beaker does not fit (") + e.what() +
                               "); expected a lower sample.fill_solid_fraction or fewer particles");
    }
  }
  world->add_wall_set(dem::make_plane(floor_wall, dem::Vec3::Zero(), dem::Vec3::UnitZ()));
  world->add_wall_set(dem::make_cylinder(beaker_wall, dem::Vec3::Zero(), dem::Vec3::UnitZ(),
                                         g.beaker_radius_m, 0.0, g.beaker_height_m, false, false,
                                         dem::Containment::inside));
  dem::WallSet rotor =
      dem::make_disc_rotor(rotor_wall, dem::Vec3(0.0, 0.0, g.disc_z_m), dem::Vec3::UnitZ(),
                           g.rotor_radius_m, g.rotor_thickness_m, s.rotor.elements / 4);
  rotor.motion.axis_point = dem::Vec3(0.0, 0.0, g.disc_z_m);
  rotor.motion.axis = dem::Vec3::UnitZ();
  world->add_wall_set(std::move(rotor));
  return world;
}

std::unique_ptr<ViscometerAssembly> assemble_viscometer(
    const io::CoupledScene& s, const std::function<SettleResult(dem::World&)>& settle_or_restore,
    const CoupledSampleOptions& options) {
  auto a = std::make_unique<ViscometerAssembly>();
  a->world = build_viscometer_world(s, a->geometry);
  initialize_sample(*a->world, s);
  a->rotor_set = *a->world->find_wall_set(rotor_wall);
  a->settling = settle_or_restore(*a->world);
  a->bed_surface_m = bed_surface(*a->world);
  CoupledParts parts = attach_coupling(*a->world, s, options);
  a->bonds = std::move(parts.bonds);
  a->clumps = std::move(parts.clumps);
  a->sample = std::move(parts.sample);
  return a;
}

double bed_surface(const dem::World& world) {
  const auto& p = world.particles();
  std::vector<double> top(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) top[i] = p.x[i].z() + p.radius[i];
  const std::size_t n = std::max<std::size_t>(1, top.size() / 20);
  std::nth_element(top.begin(), top.end() - static_cast<std::ptrdiff_t>(n), top.end());
  double s = 0.0;
  for (auto it = top.end() - static_cast<std::ptrdiff_t>(n); it != top.end(); ++it) s += *it;
  return s / static_cast<double>(n);
}

}  // namespace thixodem::driver
