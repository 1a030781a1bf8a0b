// The DEM scene's numerical domain (io::dem_domain, io/scene_dem.hpp) and the last line behind
// it: values that pass each key's range but wrap a step count (duration_s = 1e300), exhaust the
// memory (count = 1e9, elements = 4000000, a row every step of a long run) or overflow the
// energies (a sphere spinning at 1e300 rad/s) are refused at their key with the limit, exit 2;
// a state that overflows during a run faults it (exit 1, status "faulted"), never "complete".
// Wall names that the outputs would write alike are refused at the name.
#include <catch2/catch.hpp>

#include <H5Cpp.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "dem/neighbor_grid.hpp"
#include "dem/packing.hpp"
#include "dem/world.hpp"
#include "driver/dem_run.hpp"
#include "io/dem_output.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "io/scene_dem.hpp"
#include "support.hpp"

using namespace reliability_test;
namespace io = thixodem::io;
namespace dem = thixodem::dem;
namespace driver = thixodem::driver;

namespace {

// The InputError of reading and building `text` (and of its output plan for the scene's steps).
io::InputError scene_error(const std::string& text) {
  try {
    const io::DemScene s = io::parse_dem_scene(text, "scene.toml");
    const auto w = io::build_dem_world(s, 1);
    io::check_dem_output_domain(s, w->dt_s(), io::steps_for(s, w->dt_s()),
                                io::checkpoint_every_steps(s, w->dt_s()));
  } catch (const io::InputError& e) {
    return e;
  }
  FAIL("no InputError");
  throw;
}

void check(const io::InputError& e, long line, const std::string& key, const std::string& part) {
  INFO(e.what());
  CHECK(e.line() == line);
  CHECK(e.key() == key);
  CHECK(has(e.what(), part));
}

}  // namespace

TEST_CASE("a DEM duration whose step count would wrap is refused at duration_s with the limit") {
  const std::string text = replaced(cup_scene(), "steps = 400", "duration_s = 1e300");
  check(scene_error(text), line_of(text, "duration_s"), "duration_s", "at most 1e+12 time steps");
  // and end to end: exit 2 before anything is written
  const fs::path dir = scratch("duration");
  {
    std::ofstream(dir / "scene.toml") << text;
  }
  const Run r = run_cli("dem scene.toml -o out -q", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "duration_s"));
  CHECK_FALSE(fs::exists(dir / "out" / "dem.h5"));
  // the scene's steps key has the same limit
  check(scene_error(replaced(cup_scene(), "steps = 400", "steps = 2000000000000")), 3, "steps", "[1, 1e12]");
}

TEST_CASE("DEM sizes that exhaust the memory are refused at their key: particle count, rotor facets, rows, snapshots") {
  const std::string good = cup_scene();
  check(scene_error(replaced(good, "count = 40", "count = 1000000000")), line_of(good, "count = 40"),
        "particles.count", "[1, 2000000]");
  const std::string rotor = good + R"(
[[walls]]
name = "paddle"
kind = "rotor"
centre_mm = [0.0, 0.0, 30.0]
radius_mm = 5.0
thickness_mm = 1.0
elements = 4000000
)";
  check(scene_error(rotor), line_of(rotor, "elements = 4000000"), "walls[3].elements", "[12, 4096]");
  // a row every step of 1e9 steps: 1e9 rows held in memory
  const std::string long_run = replaced(replaced(good, "steps = 400", "steps = 1000000000"),
                                        "checkpoint_interval_s = 1e-3", "checkpoint_interval_s = 1.0");
  const std::string rows = replaced(replaced(long_run, "timeseries_interval_s = 1e-4", "timeseries_interval_s = 1e-5"),
                                    "snapshot_interval_s = 1e-3", "snapshot_interval_s = 1.0");
  check(scene_error(rows), line_of(rows, "timeseries_interval_s"), "timeseries_interval_s", "at most 1e+07");
  const std::string snaps = replaced(long_run, "snapshot_interval_s = 1e-3", "snapshot_interval_s = 1e-5");
  check(scene_error(snaps), line_of(snaps, "snapshot_interval_s"), "snapshot_interval_s", "at most 100000 snapshots");
}

TEST_CASE("initial speeds the time step cannot resolve are refused at the sphere's key with the limit") {
  const std::string good = cup_scene();
  const long sphere_line = line_of(good, "[[sphere]]");
  // 1e300 rad/s: a finite state whose rotational energy is infinite
  check(scene_error(replaced(good, "r_mm = 1.2", "r_mm = 1.2\nomega_rad_per_s = [0.0, 0.0, 1e300]")), sphere_line,
        "sphere[1].omega_rad_per_s", "at most 100000 rad/s");
  // 1e3 m/s at dt = 1e-5 s moves the sphere 10 mm per step, 8 radii
  check(scene_error(replaced(good, "r_mm = 1.2", "r_mm = 1.2\nv_m_per_s = [1e3, 0.0, 0.0]")), sphere_line,
        "sphere[1].v_m_per_s", "at most 120 m/s");
  check(scene_error(replaced(good, "region = \"box\"", "region = \"box\"\nvelocity_m_per_s = [0.0, 0.0, -1e300]")),
        line_of(good, "region = \"box\"") + 1, "particles.velocity_m_per_s", "at most 100 m/s");
}

TEST_CASE("a state whose energy overflows during a run faults it: status faulted, never complete, no inf written") {
  const io::DemScene s = io::parse_dem_scene(cup_scene(), "cup.toml");
  auto w = io::build_dem_world(s, 1);
  const fs::path dir = scratch("overflow");
  io::DemOutputInfo info;
  info.scene_text = s.text;
  info.scene_source = s.source_name;
  info.scene_name = s.name;
  io::DemOutput out(dir, *w, info);
  driver::DemRunCallbacks cb;
  cb.before_step = [&](dem::World& world) {
    // finite, so the engine's own state check passes; 0.5 I w^2 overflows to inf
    // (the free sphere, id 40 after the 40 packed ones, falls without a contact meanwhile)
    if (world.step_count() == 25) world.particles().omega[world.index_of(40)] = dem::Vec3(0.0, 0.0, 1e300);
  };
  const driver::DemRunResult r = driver::run_dem(*w, out, {100, 10, 5}, cb);
  REQUIRE(r.faulted);
  INFO(r.fault_message);
  CHECK(has(r.fault_message, "E_kin_rotational_J"));
  CHECK(has(r.fault_message, "particle 40"));
  CHECK(r.fault_particle_id == 40);
  H5::H5File f(r.files.h5.string(), H5F_ACC_RDONLY);
  CHECK(io::read_string_attribute(f, "status") == "faulted");
  for (const char* c : {"E_total_J", "E_kin_rotational_J"})
    for (double v : io::read_dataset(f.openGroup("/timeseries"), c)) CHECK(std::isfinite(v));
  CHECK(temporaries_in(dir) == 0);
}

TEST_CASE("wall names that the outputs would write alike are refused at the second name") {
  const std::string good = cup_scene();
  const std::string clash = replaced(good, "name = \"cup\"\nkind", "name = \"x_y\"\nkind") + R"(
[[walls]]
name = "x/y"
kind = "plane"
point_mm = [0.0, 0.0, 40.0]
normal = [0.0, 0.0, -1.0]
)";
  const io::InputError e = scene_error(clash);
  check(e, line_of(clash, "name = \"x/y\""), "walls[3].name", "\"x_y\"");
  CHECK(has(e.what(), "x/y"));
  CHECK(has(e.what(), "rename one"));
  // a plain duplicate still says so
  const std::string twice = replaced(good, "name = \"cup\"\nkind", "name = \"floor\"\nkind");
  check(scene_error(twice), line_of(twice, "name = \"floor\"", 2), "walls[2].name", "twice");
  // the sanitised form itself
  CHECK(io::hdf5_safe_name("x/y") == "x_y");
  CHECK(io::hdf5_safe_name("beaker 2.5") == "beaker_2_5");
}

TEST_CASE("a packing region or a domain of 1e35 mm gets a bounded cell grid, not an overflowing cell count") {
  // fuzz finding (fuzz/corpus/fuzz_dem_scene/finding-packing-box-1e35mm.toml): the packing's
  // hash grid counted its cells in an int64 cast of 2.7e34 (undefined), then would have
  // allocated them; the engine's cell grid did the same in int
  dem::PackingSpec spec;
  spec.count = 12;
  spec.r_min = 1e-3;
  spec.r_max = 1.5e-3;
  spec.region.shape = dem::PackingRegion::Shape::box;
  spec.region.box_min = dem::Vec3(-8e-3, -8e-3, 0.0);
  spec.region.box_max = dem::Vec3(8e-3, 8.2e31, 12e-3);
  const auto packed = dem::random_loose_packing(spec);
  CHECK(packed.size() == 12);
  dem::CellGrid grid;
  grid.configure(dem::Vec3(0.0, 0.0, 0.0), dem::Vec3(1e32, 1e32, 1e32), 3e-3, 1 << 20);
  CHECK(grid.cells() <= std::size_t{1} << 20);
  CHECK(grid.cells() >= 1);
  // the scene itself ends in an input error (its particles lie outside the cup), quickly
  const std::string text = test_support::slurp(fs::path(THIXODEM_SOURCE_DIR) / "fuzz" / "corpus" / "fuzz_dem_scene" /
                                               "finding-packing-box-1e35mm.toml");
  CHECK_THROWS_AS(io::build_dem_world(io::parse_dem_scene(text, "finding.toml"), 1), io::InputError);
}
