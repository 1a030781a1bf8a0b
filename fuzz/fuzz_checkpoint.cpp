// libFuzzer target: checkpoint restore. The input is the bytes of a checkpoint file
// (DIR/checkpoint.h5, io/dem_checkpoint.hpp; the corpus holds real ones to mutate). It is read
// as `thixodem dem --restart` reads it, from memory (io::read_dem_checkpoint_image: the same
// seal check, reader and checks over an HDF5 file image, so no input is written to disk; the
// test `fuzz corpus: fuzz_checkpoint read from memory …` holds it to the file reader on the
// corpus); when that succeeds, the world of the scene it carries is built (small scenes only),
// checked against it (dem::checkpoint_mismatch), restored and stepped. Every input must end in
// an io::InputError (a damaged or foreign checkpoint), a dem::SimulationError (a state that
// faults at a step), or a restored run; anything else is a finding.
//
// Two modes. By default the input is the file as it lies on a disk: a damaged one meets the
// seal (io/sealed_file.hpp) first, and only intact files reach libhdf5 and the checks beneath.
// With THIXODEM_FUZZ_RESEAL=1 in the environment every input is sealed before it is read (its
// first 512 bytes replaced by a valid seal of the rest), so that mutations of the HDF5 contents
// reach libhdf5 and the reader's own checks: a file no damage produces (only a writer of the
// seal can), where libhdf5's own faults on damaged metadata are reachable again.
#include <H5public.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "dem/errors.hpp"
#include "dem/world_checkpoint.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/input_error.hpp"
#include "io/scene_dem.hpp"
#include "io/sealed_file.hpp"

// HDF5 allocates each open file's metadata cache (over 1 MB, zeroed) from its free list of that
// structure, which by default keeps at most 64 KiB: every close returned it to malloc and every
// open took fresh pages (under ASan a new mapping, faulted in page by page), most of an input's
// time. Larger free-list limits keep the memory between inputs; what HDF5 reads and checks is
// the same.
namespace {
bool reseal = false;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  H5set_free_list_limits(64 << 20, 16 << 20, 64 << 20, 16 << 20, 64 << 20, 16 << 20);
  const char* r = std::getenv("THIXODEM_FUZZ_RESEAL");
  reseal = r && std::strcmp(r, "1") == 0;
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace thixodem;
  // the world of the last scene text seen, reused: a restore replaces its whole state (that is
  // what a bit-identical restart needs), and most inputs carry the same scene
  static std::string world_text;
  static std::unique_ptr<dem::World> world;
  std::vector<char> sealed;
  if (reseal && size > io::seal_block_bytes) {
    sealed.assign(data, data + size);
    io::seal_image(sealed);
    data = reinterpret_cast<const std::uint8_t*>(sealed.data());
  }
  try {
    const io::DemCheckpoint c = io::read_dem_checkpoint_image(data, size, "checkpoint.h5");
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
    // two steps reach every part of a step from the restored state (forces from the restored
    // contacts and walls, the integration, the contact update, the neighbour list); more steps
    // only repeat them
    world->advance(2);
  } catch (const io::InputError&) {
  } catch (const dem::SimulationError&) {
    world.reset();  // a faulted world is not reused
  }
  return 0;
}
