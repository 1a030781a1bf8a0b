#include "driver/settle_cache.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <system_error>

#include "io/content_hash.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/hdf5_writer.hpp"
#include "thixodem_version.hpp"

namespace thixodem::driver {
namespace fs = std::filesystem;
namespace {

constexpr int cache_format = 1;

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

// The settling's law (settling_law: rolling resistance off), so not its rolling keys.
std::string contact_text(const dem::ContactParams& p) {
  return num(p.k_n) + " " + num(p.k_s) + " " + num(p.C_n) + " " + num(p.C_s) + " " + num(p.friction);
}

// An exclusive flock held for the object's life (released by the kernel if the process dies).
class FileLock {
 public:
  FileLock(const fs::path& file, const std::function<void(const std::string&)>& log) {
    fd_ = ::open(file.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw std::system_error(errno, std::generic_category(), "cannot open the settle cache lock " + file.string());
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      if (log) log("another run is settling the same sample: waiting for it (" + file.string() + ")");
      if (::flock(fd_, LOCK_EX) != 0) {
        ::close(fd_);
        throw std::system_error(errno, std::generic_category(), "cannot lock " + file.string());
      }
    }
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the lock
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
};

void write_settle_result(H5::Group& g, const std::string& key, const SettleResult& r) {
  io::write_text(g, "key", key);
  io::write_attribute(g, "t_s", r.t_s);
  io::write_attribute(g, "steps", static_cast<double>(r.steps));
  io::write_attribute(g, "kinetic_energy_J", r.kinetic_energy_J);
  io::write_attribute(g, "threshold_J", r.threshold_J);
  io::write_attribute(g, "converged", r.converged ? 1.0 : 0.0);
  io::write_attribute(g, "wall_s", r.wall_s);
}

double attr(const H5::Group& g, const char* name) { return io::read_number_attribute(g, name); }

}  // namespace

fs::path settle_cache_dir(const io::SettleSpec& spec) {
  if (!spec.cache_dir.empty()) return spec.cache_dir;
  if (const char* d = std::getenv("THIXODEM_CACHE_DIR"); d && *d) return d;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return fs::path(d) / "thixodem";
  if (const char* d = std::getenv("HOME"); d && *d) return fs::path(d) / ".cache" / "thixodem";
  return fs::path(".thixodem-cache");
}

dem::ContactParams settling_law(dem::ContactParams p) {
  p.rolling_friction = 0.0;
  return p;
}

std::string settle_cache_key(const io::CoupledScene& s, int threads) {
  std::string k;
  k += "thixodem settled sample, cache format " + std::to_string(cache_format) + "\n";
  k += std::string("build ") + version + " " + git_hash + "\n";
  k += "test " + std::string(io::to_string(s.test)) + "\n";
  k += "sample " + std::to_string(s.sample.particles) + " " + num(s.sample.r_min_m) + " " +
       num(s.sample.r_max_m) + " " + num(s.sample.density_kg_per_m3) + " " +
       num(s.sample.fill_solid_fraction) + " seed " + std::to_string(s.seed) + "\n";
  if (s.test == io::CoupledTest::flow_table) {
    k += "cone " + num(s.cone.top_diameter_m) + " " + num(s.cone.bottom_diameter_m) + " " +
         num(s.cone.height_m) + "\n";
    k += "table " + num(s.table.diameter_m) + "\n";
  } else {
    k += "beaker " + num(s.beaker.inner_diameter_m) + "\n";
    k += "rotor " + num(s.rotor.diameter_m) + " " + num(s.rotor.thickness_m) + " " +
         std::to_string(s.rotor.elements) + " " + num(s.rotor.immersion_m) + "\n";
  }
  k += "contact particle " + contact_text(s.particle_contact) + "\n";
  // What the settling ran with: the test's walls and step unless [settle] gives its own.
  k += "contact wall " + contact_text(s.settle.wall_contact.value_or(s.wall_contact)) + "\n";
  k += "dem " + num(s.settle.dt_safety.value_or(s.dem.dt_safety)) + " " + num(s.dem.density_scale) +
       " " + num(s.dem.skin_m) + "\n";
  k += "settle " + num(s.settle.min_s) + " " + num(s.settle.max_s) + " " + num(s.settle.kinetic_energy_ratio) + "\n";
  k += "threads " + std::to_string(threads) + " " + dem::to_string(s.balance) + "\n";
  return k;
}

fs::path settle_cache_file(const io::CoupledScene& s, int threads) {
  return settle_cache_dir(s.settle) / ("settle-" + io::content_hash_hex(settle_cache_key(s, threads)) + ".h5");
}

namespace {

CachedSettle settle_or_load(dem::World& world, const io::CoupledScene& scene,
                            const std::function<void(const std::string&)>& log,
                            const std::function<void(double, double, double)>& progress) {
  CachedSettle out;
  if (!scene.settle.cache) {
    out.result = settle(world, scene.settle, 0.01, progress);
    return out;
  }
  const std::string key = settle_cache_key(scene, world.threads());
  out.file = settle_cache_file(scene, world.threads());
  fs::create_directories(out.file.parent_path());
  fs::path lock_file = out.file;
  lock_file.replace_extension(".lock");
  const FileLock lock(lock_file, log);
  // temporaries of this cache file left by a killed run (only the lock holder writes them)
  const std::string tmp_prefix = "." + out.file.filename().string() + ".tmp.";
  for (const auto& e : fs::directory_iterator(out.file.parent_path()))
    if (e.path().filename().string().rfind(tmp_prefix, 0) == 0) fs::remove(e.path());
  if (fs::exists(out.file)) {
    try {
      const io::DemCheckpoint c = io::read_dem_checkpoint(out.file);
      bool match = false;
      SettleResult r;
      io::read_checkpoint_section(out.file, "settle", [&](const H5::Group& g) {
        match = io::read_text(g, "key") == key;
        r.t_s = attr(g, "t_s");
        r.steps = static_cast<std::uint64_t>(attr(g, "steps"));
        r.kinetic_energy_J = attr(g, "kinetic_energy_J");
        r.threshold_J = attr(g, "threshold_J");
        r.converged = attr(g, "converged") != 0.0;
        r.wall_s = attr(g, "wall_s");
      });
      if (match) {
        world.restore(c.world);
        out.result = r;
        out.from_cache = true;
        if (log) log("settled sample from the cache " + out.file.string());
        return out;
      }
      if (log) log("the cache file " + out.file.string() + " holds another sample: settling again");
    } catch (const std::exception& e) {
      if (log) log("the cache file " + out.file.string() + " cannot be used (" + e.what() + "): settling again");
    }
  }
  out.result = settle(world, scene.settle, 0.01, progress);
  io::DemCheckpointMeta meta;
  meta.scene_text = key;
  meta.scene_source = scene.source_name;
  meta.scene_name = scene.name + " (settled sample)";
  const SettleResult r = out.result;
  io::write_dem_checkpoint(out.file, world, meta, io::DemOutputPosition{}, nullptr, nullptr,
                           {{"settle", [&](H5::Group& g) { write_settle_result(g, key, r); }}});
  if (log) log("settled sample stored in the cache " + out.file.string());
  return out;
}

}  // namespace

CachedSettle settle_with_cache(dem::World& world, const io::CoupledScene& scene,
                               const std::function<void(const std::string&)>& log,
                               const std::function<void(double, double, double)>& progress) {
  const io::SettleSpec& spec = scene.settle;
  const dem::ContactParams test_particle = world.particle_params(), test_wall = world.wall_params();
  const bool rolling = test_particle.rolling_friction > 0.0 || test_wall.rolling_friction > 0.0 ||
                       (spec.wall_contact && spec.wall_contact->rolling_friction > 0.0);
  if (!spec.wall_contact && !spec.dt_safety && !rolling) return settle_or_load(world, scene, log, progress);
  // The settling's own shortcuts, then the test's: the same packing for tests that differ only
  // in their wall stiffness or time step (a cached packing was settled with these, and restoring
  // it brings them back, so the test's are set after either way). The settling never has
  // rolling resistance (settling_law): a packing at rest without it stays at rest with it (the
  // rolling springs start from zero and only resist), so scenes that differ only in their
  // rolling resistance — the points of a calibration — share one settled packing.
  const double test_safety = world.dt_safety();
  world.set_dt_safety(spec.dt_safety.value_or(test_safety));
  world.set_contact_params(settling_law(test_particle), settling_law(spec.wall_contact.value_or(test_wall)));
  CachedSettle out = settle_or_load(world, scene, log, progress);
  world.set_dt_safety(test_safety);
  world.set_contact_params(test_particle, test_wall);
  if (log) {
    char line[160];
    std::snprintf(line, sizeof line,
                  "the test's numerics after the settling: walls k_n = %g N/m, dt = %.4g s (%g x critical)",
                  test_wall.k_n, world.dt_s(), test_safety);
    log(line);
  }
  return out;
}

}  // namespace thixodem::driver
