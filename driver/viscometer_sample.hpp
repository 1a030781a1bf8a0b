#pragma once
// The B-type viscometer's sample as a DEM world (paper §3.1, §3.3, Fig. 6): a flat-bottomed
// beaker (floor plane + inside cylinder), the #3 disc rotor as `elements` triangles, and the
// sample's particles filled loosely around the disc, to be settled under gravity.
//
// Where the disc goes: the paper gives no immersion depth. The disc's mid-plane is put
// `immersion_m` below the surface the bed is expected to have once settled (solid volume /
// (settled solid fraction × beaker area)); the surface actually reached is measured after
// settling and reported (ViscometerGeometry::bed_surface_m).
//
// The fill: random sequential addition (dem/packing.hpp) at the scene's loose solid fraction,
// in the full cylinder below the disc and above it (the disc's own slab is left empty: it is
// thinner than a particle); the bed then settles around the disc through the annular gap.
//
// Density scaling (DemSpec::density_scale = S): densities × S and gravity / S, so every weight
// and every static force stays as it is while inertia grows S-fold; the critical time step
// grows by √S. Quasi-static flows tolerate it (the inertial number grows by √S); what it costs
// in torque is measured (bench/RESULTS.md), not assumed.
#include <functional>
#include <memory>

#include "dem/bond_network.hpp"
#include "dem/clump_system.hpp"
#include "dem/world.hpp"
#include "driver/coupled_sample.hpp"
#include "driver/sample_assembly.hpp"
#include "driver/settle.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

struct ViscometerGeometry {
  double beaker_radius_m = 0.0;
  double beaker_height_m = 0.0;   // the cylinder wall's height (above the loose fill)
  double rotor_radius_m = 0.0;    // circumradius of the disc polygon
  double rotor_thickness_m = 0.0;
  double disc_z_m = 0.0;          // disc mid-plane height above the floor
  double expected_surface_m = 0.0;  // bed surface expected after settling
  double fill_top_m = 0.0;        // top of the loose fill
  double solid_volume_m3 = 0.0;
};

// Names of the wall sets in the world.
inline constexpr const char* floor_wall = "floor";
inline constexpr const char* beaker_wall = "beaker";
inline constexpr const char* rotor_wall = "rotor";

// The settled solid fraction assumed to place the disc (random packings of frictional spheres
// of radii in a 1:2 range settle at 0.58–0.62).
inline constexpr double expected_settled_solid_fraction = 0.60;

ViscometerGeometry viscometer_geometry(const io::CoupledScene& scene);

// The world of the sample, not initialised: walls and the loose fill (particle ids in fill
// order), gravity and densities scaled by the scene's density_scale, the world configuration
// (threads, balance, dt_safety, skin) from the scene. Throws io::InputError (at [sample] or
// [rotor]) when the fill does not fit.
std::unique_ptr<dem::World> build_viscometer_world(const io::CoupledScene& scene,
                                                   ViscometerGeometry& geometry);

// The sample of a viscometer run, assembled: the world (initialised, settled), the bond network
// registered as its bonded law, the clump system as an extension, and the coupled sample over
// them with the population in its mixing state. The members are owned here and refer to each
// other, so the assembly does not move.
struct ViscometerAssembly {
  std::unique_ptr<dem::World> world;
  ViscometerGeometry geometry;
  std::unique_ptr<dem::BondNetwork> bonds;
  std::unique_ptr<dem::ClumpSystem> clumps;
  std::unique_ptr<CoupledSample> sample;
  std::size_t rotor_set = 0;
  SettleResult settling;
  double bed_surface_m = 0.0;
};
// Builds and initialises the world, then `settle_or_restore(world)` brings it to its settled
// state (settling it, or restoring it from a cache), then the bonds, clumps and the coupled
// sample are attached.
std::unique_ptr<ViscometerAssembly> assemble_viscometer(
    const io::CoupledScene& scene,
    const std::function<SettleResult(dem::World&)>& settle_or_restore,
    const CoupledSampleOptions& options);

// Height of the bed surface: the mean top (z + r) of the highest 5 % of the particles, m.
double bed_surface(const dem::World& world);

}  // namespace thixodem::driver
