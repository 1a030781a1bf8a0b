// libFuzzer target: a DEM scene (docs/DEM_IO.md) read from arbitrary text and, when it holds few
// particles, built and initialised as `thixodem dem` would (packing, walls, time step, the
// numerical domain, the output plan). Any input must end in a world or an io::InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/input_error.hpp"
#include "io/scene_dem.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace thixodem;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const io::DemScene scene = io::parse_dem_scene(text, "fuzz.toml");
    // building packs the particles: only small scenes, so that one input stays well under 1 s
    const std::size_t packed = scene.packing ? scene.packing->count : 0;
    if (packed + scene.spheres.size() > 64 || scene.walls.size() > 8) return 0;
    const auto world = io::build_dem_world(scene, 1);
    const double dt = world->dt_s();
    const std::uint64_t steps = io::steps_for(scene, dt);
    io::check_dem_output_domain(scene, dt, steps, io::checkpoint_every_steps(scene, dt));
  } catch (const io::InputError&) {
  }
  return 0;
}
