#pragma once
// The settled sample, cached on disk: a sample is filled and settled once, and every later run
// with the same settle inputs starts from the stored state (the settling of a 5903-particle
// beaker is a few hundred thousand DEM steps).
//
// Key: every input the settled state depends on, written out as text — the scene's sample,
// beaker, rotor, contacts, the DEM settings, the settle criterion, the seed, the thread count
// and balance (threads change the rounding of the sums), and the build (version and git hash:
// another engine may settle differently). The file is
//     CACHE_DIR/settle-<16 hex digits of the key's hash>.h5
// a DEM checkpoint of the settled world (io/dem_checkpoint.hpp) with a section "settle" holding
// the key text (compared on reading, so a hash collision is a miss, never a wrong sample) and
// the settling's figures.
//
// Safety: a run takes an exclusive lock (flock) on CACHE_DIR/settle-<hash>.lock before it
// looks, so a second run with the same key waits for the first and then reads its result
// instead of settling again; the lock dies with its process (a kill leaves no stale lock). The
// file is written under a temporary name and renamed (a kill leaves no partial cache file);
// temporaries a killed run left are removed by the next holder of the lock. A cache file that
// cannot be read (damaged, of an older format) is settled again and replaced.
//
// CACHE_DIR: [settle] cache_dir, else $THIXODEM_CACHE_DIR, else $XDG_CACHE_HOME/thixodem, else
// $HOME/.cache/thixodem.
#include <filesystem>
#include <functional>
#include <string>

#include "dem/world.hpp"
#include "driver/settle.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

std::filesystem::path settle_cache_dir(const io::SettleSpec& spec);
// The law a sample settles with: the scene's without rolling resistance (settle_with_cache).
dem::ContactParams settling_law(dem::ContactParams p);
// The key text of a scene's settled sample on `threads` threads.
std::string settle_cache_key(const io::CoupledScene& scene, int threads);
std::filesystem::path settle_cache_file(const io::CoupledScene& scene, int threads);

struct CachedSettle {
  SettleResult result;
  bool from_cache = false;
  std::filesystem::path file;  // empty when the cache is off
};

// Brings the initialised, freshly filled `world` of `scene` to its settled state: from the
// cache when it holds this key, otherwise by settling (driver/settle.hpp) and storing the
// result. `log` gets one line per event (cache hit, miss, write, waiting for a lock). Where the
// scene's [settle] gives its own wall law or dt_safety, the settling (and the key) use them and
// the world has the test's again on return. The settling never has rolling resistance
// (settling_law); the world has the scene's again on return.
CachedSettle settle_with_cache(dem::World& world, const io::CoupledScene& scene,
                               const std::function<void(const std::string&)>& log = {},
                               const std::function<void(double, double, double)>& progress = {});

}  // namespace thixodem::driver
