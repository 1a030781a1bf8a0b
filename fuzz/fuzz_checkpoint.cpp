// libFuzzer target: checkpoint restore. The input is the bytes of a checkpoint file
// (DIR/checkpoint.h5, io/dem_checkpoint.hpp; the corpus holds real ones to mutate). It is read
// as `thixodem dem --restart` reads it; when that succeeds, the world of the scene it carries is
// built (small scenes only), checked against it (dem::checkpoint_mismatch), restored and stepped.
// Every input must end in an io::InputError (a damaged or foreign checkpoint), a
// dem::SimulationError (a state that faults at a step), or a restored run; anything else is a
// finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "dem/errors.hpp"
#include "dem/world_checkpoint.hpp"
#include "io/atomic_file.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/input_error.hpp"
#include "io/scene_dem.hpp"

namespace {
std::filesystem::path scratch_file() {
  static const std::filesystem::path p = [] {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                      ("thixodem-fuzz-checkpoint-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir / "checkpoint.h5";
  }();
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace thixodem;
  const std::filesystem::path file = scratch_file();
  io::write_file_checked(file, reinterpret_cast<const char*>(data), size);
  // the world of the last scene text seen, reused: a restore replaces its whole state (that is
  // what a bit-identical restart needs), and most inputs carry the same scene
  static std::string world_text;
  static std::unique_ptr<dem::World> world;
  try {
    const io::DemCheckpoint c = io::read_dem_checkpoint(file);
    if (!world || c.meta.scene_text != world_text) {
      world.reset();
      const io::DemScene scene = io::parse_dem_scene(c.meta.scene_text, "checkpoint scene");
      const std::size_t packed = scene.packing ? scene.packing->count : 0;
      if (packed + scene.spheres.size() > 64 || scene.walls.size() > 8) return 0;
      world = io::build_dem_world(scene, 1);
      world_text = c.meta.scene_text;
    }
    if (!dem::checkpoint_mismatch(*world, c.world).empty()) return 0;
    world->restore(c.world);
    world->advance(5);
  } catch (const io::InputError&) {
  } catch (const dem::SimulationError&) {
    world.reset();  // a faulted world is not reused
  }
  return 0;
}
