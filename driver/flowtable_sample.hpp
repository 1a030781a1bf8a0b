#pragma once
// The flow table's sample as a DEM world (paper §3.1, Figs 2–3): a flat table (a plane, the
// wall friction f^w of [contact.wall]) and the truncated cone standing on it (40 / 90 mm inner
// diameter at top / bottom, 75 mm high), filled loosely and settled under gravity.
//
// The filling collar: read with the project's radii (1.5–3.0 mm, physics-audit convention 5)
// the paper's 4378 particles hold 232 cm³ of solid, more than the cone's 261 cm³ holds at the
// solid fraction of a settled random packing (about 0.6: 157 cm³). The cone therefore carries a
// cylindrical collar of its top diameter above it (as the filling collar of the standard flow
// tests), part of the same wall set, tall enough for the loose fill; the settled sample stands
// in the cone and in the collar, and both are lifted together. A scene with fewer particles
// (about 2950 fill the cone alone) leaves the collar empty. docs/COUPLING.md §8 says what that
// means for the comparison with Table 1.
//
// The fill: random sequential addition (dem/packing.hpp) at the scene's loose solid fraction in
// horizontal slabs of the cone (each a cylinder of the cone's radius at the slab's top, so every
// sphere is inside the cone), then in the collar.
//
// The grid box of the DEM spans the table's diameter (with its rim) and the lifted cone
// (WorldConfig::domain).
#include <functional>
#include <memory>

#include "dem/world.hpp"
#include "driver/coupled_sample.hpp"
#include "driver/sample_assembly.hpp"
#include "driver/settle.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

struct FlowTableGeometry {
  double cone_bottom_radius_m = 0.0, cone_top_radius_m = 0.0, cone_height_m = 0.0;
  double collar_height_m = 0.0;   // the collar above the cone's top (0: none)
  double fill_top_m = 0.0;        // top of the loose fill
  double solid_volume_m3 = 0.0;   // expected, from the radius distribution
  double cone_volume_m3 = 0.0;
  double table_radius_m = 0.0;
  double domain_top_m = 0.0;      // top of the grid box
};

// Names of the wall sets in the world.
inline constexpr const char* table_wall = "table";
inline constexpr const char* cone_wall = "cone";
// The table's rim: a low cylinder at the table's edge, moving with the table. A sphere rolls on
// a flat frictional plane without end (the contact law has no rolling resistance); the rim
// keeps such strays on the table (in the DEM's grid box) instead of letting them roll away.
inline constexpr const char* rim_wall = "table_rim";

// The wall sets of the flow table in its world.
struct FlowTableWalls {
  std::size_t cone = 0, table = 0, rim = 0;
};

FlowTableGeometry flowtable_geometry(const io::CoupledScene& scene);

// The world of the sample, not initialised: the table, the cone with its collar and the loose
// fill (particle ids in fill order), gravity and densities scaled by the scene's density_scale,
// the world configuration from the scene. io::InputError (at [sample]) when the fill does not fit.
std::unique_ptr<dem::World> build_flowtable_world(const io::CoupledScene& scene,
                                                  FlowTableGeometry& geometry);

struct FlowTableAssembly {
  std::unique_ptr<dem::World> world;
  FlowTableGeometry geometry;
  CoupledParts coupling;
  FlowTableWalls walls;
  SettleResult settling;
};
// Builds and initialises the world, `settle_or_restore(world)` brings it to its settled state
// (settling, a cache, or the settled state of an earlier test time), then the coupling is
// attached with the population in its mixing state: a fresh sample.
std::unique_ptr<FlowTableAssembly> assemble_flowtable(
    const io::CoupledScene& scene,
    const std::function<SettleResult(dem::World&)>& settle_or_restore,
    const CoupledSampleOptions& options);

}  // namespace thixodem::driver
