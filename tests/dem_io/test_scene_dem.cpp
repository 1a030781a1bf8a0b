// The DEM scene reader (io/scene_dem.hpp): every class of bad input is an io::InputError that
// names the file, the line and the key; engine set-up refusals (dem::SetupError) are mapped back
// to the scene entry that caused them; unit conversions (mm, rpm) and the bundled scenes.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <string>

#include "bench/support/standard_scene.hpp"
#include "dem_io_support.hpp"
#include "io/input_error.hpp"
#include "io/scene_dem.hpp"

using namespace dem_io_test;
using thixodem::io::InputError;
namespace io = thixodem::io;
namespace dem = thixodem::dem;

namespace {

const char* const kFile = "scene.toml";

// Parsing (and, when `build`, building the world of) `text` throws an InputError at `line` for
// `key`, whose message contains `words`.
void expect_input_error(const std::string& text, long line, const std::string& key,
                        const std::string& words, bool build = false) {
  try {
    const io::DemScene s = io::parse_dem_scene(text, kFile);
    if (build) (void)io::build_dem_world(s, 1);
    FAIL("no InputError for key " << key);
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK(e.file() == kFile);
    REQUIRE(e.line().has_value());
    CHECK(*e.line() == line);
    CHECK(e.key() == key);
    CHECK(std::string(e.what()).find(words) != std::string::npos);
    // the user-facing format: "file:line: key 'k': ..."
    CHECK(std::string(e.what()).rfind(std::string(kFile) + ":" + std::to_string(line) + ":", 0) == 0);
  }
}

}  // namespace

TEST_CASE("the tiny scene parses and builds: two spheres and two walls in SI units") {
  const io::DemScene s = io::parse_dem_scene(tiny_scene(), kFile);
  REQUIRE(s.spheres.size() == 2);
  CHECK(s.spheres[1].x.x() == Approx(0.010).epsilon(1e-15));  // mm -> m
  CHECK(s.spheres[0].radius == Approx(0.002).epsilon(1e-15));
  CHECK(s.config.dt_s == 1e-5);
  REQUIRE(s.walls.size() == 2);
  CHECK(s.walls[1].containment == dem::Containment::inside);
  const auto w = io::build_dem_world(s, 1);
  CHECK(w->particles().size() == 2);
  CHECK(w->time_step().ratio < 0.1);
  CHECK(io::steps_for(s, w->dt_s()) == 10);
}

TEST_CASE("zero radius of a sphere is refused at its line and key") {
  const std::string t = replaced(tiny_scene(), "r_mm = 2.0", "r_mm = 0.0");
  expect_input_error(t, line_of(t, "r_mm = 0.0"), "sphere[1].r_mm", "radius > 0");
}

TEST_CASE("negative density of the packed particles is refused at its line and key") {
  const std::string t = tiny_scene() + R"(
[particles]
count = 10
r_min_mm = 1.0
r_max_mm = 1.5
density_kg_per_m3 = -2500
region = "cylinder"
rho_max_mm = 25.0
z_min_mm = 20.0
z_max_mm = 40.0
)";
  expect_input_error(t, line_of(t, "density_kg_per_m3 = -2500"), "particles.density_kg_per_m3",
                     "density > 0");
}

TEST_CASE("zero normal stiffness is refused at its line and key") {
  const std::string t = replaced(tiny_scene(), "k_n_N_per_m = 1000", "k_n_N_per_m = 0");
  expect_input_error(t, line_of(t, "k_n_N_per_m = 0"), "contact.particle.k_n_N_per_m",
                     "stiffness > 0");
}

TEST_CASE("negative stiffness in a wall's own contact table is refused at its line and key") {
  const std::string t = tiny_scene() + R"(
[walls.contact]
k_n_N_per_m = 1000
k_s_N_per_m = -5
friction = 0.4
)";
  expect_input_error(t, line_of(t, "k_s_N_per_m = -5"), "walls[2].contact.k_s_N_per_m",
                     "stiffness > 0");
}

TEST_CASE("a damping fraction of 1 or more is refused") {
  const std::string t = replaced(tiny_scene(), "C_n = 0.2", "C_n = 1.0");
  expect_input_error(t, line_of(t, "C_n = 1.0"), "contact.particle.C_n", "[0, 1)");
}

TEST_CASE("rolling resistance: read from a contact table, refused outside [0, 1] at its line and key") {
  const std::string ok = replaced(tiny_scene(), "C_n = 0.2", "C_n = 0.2\nrolling_friction = 0.25\nrolling_damping = 0.1");
  const io::DemScene s = io::parse_dem_scene(ok, kFile);
  CHECK(s.particle_contact.rolling_friction == 0.25);
  CHECK(s.particle_contact.rolling_damping == 0.1);
  CHECK(s.wall_contact.rolling_friction == 0.0);  // default: the paper's contact, none
  const std::string high = replaced(tiny_scene(), "C_n = 0.2", "C_n = 0.2\nrolling_friction = 1.5");
  expect_input_error(high, line_of(high, "rolling_friction = 1.5"), "contact.particle.rolling_friction", "[0, 1]");
  const std::string damp = replaced(tiny_scene(), "C_n = 0.2", "C_n = 0.2\nrolling_damping = 1");
  expect_input_error(damp, line_of(damp, "rolling_damping = 1"), "contact.particle.rolling_damping", "[0, 1)");
}

TEST_CASE("an unknown key is reported with a did-you-mean hint") {
  // an optional key misspelt: reported as unknown, at its own line
  const std::string t = replaced(tiny_scene(), "seed = 3", "sede = 3");
  expect_input_error(t, line_of(t, "sede = 3"), "sede", "seed");
  // a required key misspelt: reported as missing, pointing at the typo
  const std::string u = replaced(tiny_scene(), "friction = 0.3\n\n[[sphere]]", "frction = 0.3\n\n[[sphere]]");
  expect_input_error(u, line_of(u, "[contact.wall]"), "contact.wall.friction",
                     "found 'frction' on line " + std::to_string(line_of(u, "frction")));
}

TEST_CASE("a scene without a run length names steps or duration_s") {
  const std::string t = replaced(tiny_scene(), "steps = 10\n", "");
  try {
    (void)io::parse_dem_scene(t, kFile);
    FAIL("no InputError");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("duration_s") != std::string::npos);
    CHECK(e.key() == "steps");
  }
}

TEST_CASE("a dt above the critical step is refused at dt_s with the critical value") {
  // dt_crit of the tiny scene ~ 3e-4 s (k = 1000 N/m, m* = 4.2e-5 kg, C_n = 0.2)
  const std::string t = replaced(tiny_scene(), "dt_s = 1e-5", "dt_s = 1e-2");
  expect_input_error(t, line_of(t, "dt_s = 1e-2"), "dt_s", "above the critical step", true);
}

TEST_CASE("overlapping initial spheres are refused at the later sphere's entry") {
  // centres 3 mm apart, radii 2 mm: overlap 1 mm = 0.5 r, far beyond the 1e-3 tolerance
  const std::string t = replaced(tiny_scene(), "x_mm = [10.0, 0.0, 10.0]", "x_mm = [3.0, 0.0, 10.0]");
  expect_input_error(t, line_of(t, "[[sphere]]", 2), "sphere[2]", "overlap", true);
}

TEST_CASE("a sphere outside the beaker is refused at its entry naming the wall") {
  const std::string t = replaced(tiny_scene(), "x_mm = [10.0, 0.0, 10.0]", "x_mm = [40.0, 0.0, 10.0]");
  expect_input_error(t, line_of(t, "[[sphere]]", 2), "sphere[2]", "outside wall 'beaker'", true);
}

TEST_CASE("a sphere below the floor is refused at its entry") {
  const std::string t = replaced(tiny_scene(), "x_mm = [0.0, 0.0, 10.0]", "x_mm = [0.0, 0.0, -5.0]");
  expect_input_error(t, line_of(t, "[[sphere]]", 1), "sphere[1]", "floor", true);
}

TEST_CASE("a packing that cannot be placed is refused at the particles count") {
  const std::string t = tiny_scene() + R"(
[particles]
count = 100000
r_min_mm = 1.0
r_max_mm = 1.5
density_kg_per_m3 = 2500
region = "cylinder"
rho_max_mm = 25.0
z_min_mm = 20.0
z_max_mm = 40.0
)";
  expect_input_error(t, line_of(t, "[particles]"), "particles.count", "could not place", true);
}

TEST_CASE("a rotor element count that is not a multiple of 4 is refused") {
  const std::string t = tiny_scene() + R"(
[[walls]]
name = "rotor"
kind = "rotor"
centre_mm = [0.0, 0.0, 30.0]
radius_mm = 10.0
thickness_mm = 1.6
elements = 30
rpm = 10
)";
  expect_input_error(t, line_of(t, "elements = 30"), "walls[3].elements", "multiple of 4");
}

TEST_CASE("duplicate wall names are refused") {
  const std::string t = replaced(tiny_scene(), "name = \"beaker\"", "name = \"floor\"");
  expect_input_error(t, line_of(t, "name = \"floor\"", 2), "walls[2].name", "unique");
}

TEST_CASE("rotation is read in rpm and a speed schedule as a table of rad/s") {
  const std::string t = tiny_scene() + R"(
[[walls]]
name = "rotor"
kind = "rotor"
centre_mm = [0.0, 0.0, 30.0]
radius_mm = 10.0
thickness_mm = 1.6
speed_schedule = [ { t_s = 0.0, rpm = 0.5 }, { t_s = 30.0, rpm = 0.5 }, { t_s = 30.0, rpm = 1.0 } ]

[[walls]]
name = "cone"
kind = "cone"
r_bottom_mm = 45.0
r_top_mm = 20.0
z_bottom_mm = 0.0
z_top_mm = 75.0
lift_speed_mm_per_s = 5.0
lift_start_s = 1.0
)";
  const io::DemScene s = io::parse_dem_scene(t, kFile);
  REQUIRE(s.walls.size() == 4);
  const dem::WallSet& rotor = s.walls[2];
  CHECK(rotor.triangles.size() == 32);  // default: 32 elements, the paper's rotor
  REQUIRE(rotor.motion.omega_rad_s.size() == 3);
  const double rpm = 2.0 * std::numbers::pi / 60.0;
  CHECK(rotor.motion.omega_rad_s[0] == Approx(0.5 * rpm).epsilon(1e-15));
  CHECK(rotor.motion.omega_rad_s[2] == Approx(1.0 * rpm).epsilon(1e-15));
  CHECK(rotor.motion.omega_at(31.0) == Approx(1.0 * rpm).epsilon(1e-15));  // the step at t = 30 s
  const dem::WallSet& cone = s.walls[3];
  CHECK(cone.motion.velocity.z() == Approx(0.005).epsilon(1e-15));  // mm/s -> m/s along +z
  CHECK(cone.motion.start_s == 1.0);
  CHECK(cone.motion.velocity_at(0.5).norm() == 0.0);
}

TEST_CASE("a plane cannot be given a rotation") {
  const std::string t = replaced(tiny_scene(), "normal = [0.0, 0.0, 1.0]", "normal = [0.0, 0.0, 1.0]\nrpm = 5");
  expect_input_error(t, line_of(t, "rpm = 5"), "walls[1].rpm", "cannot rotate");
}

TEST_CASE("settle.toml describes exactly the standard benchmark world") {
  const io::DemScene s = io::read_dem_scene(std::string(THIXODEM_SOURCE_DIR) + "/scenes/dem/settle.toml");
  thixodem::bench::StandardScene ref;
  CHECK(s.particle_contact == ref.contact);
  CHECK(s.wall_contact == ref.contact);
  CHECK(s.config.dt_s == ref.dt_s);
  CHECK(s.config.skin_m == Approx(ref.skin_m).epsilon(1e-15));
  dem::World a(s.config, s.particle_contact, s.wall_contact);
  io::populate_dem_world(a, s);
  dem::World b(thixodem::bench::standard_config(ref, 1), ref.contact, ref.contact);
  thixodem::bench::populate_standard_world(b, ref);
  REQUIRE(a.particles().size() == ref.particles);
  REQUIRE(b.particles().size() == ref.particles);
  double max_dx = 0.0, max_dr = 0.0;
  for (std::size_t i = 0; i < ref.particles; ++i) {
    max_dx = std::max(max_dx, (a.particles().x[i] - b.particles().x[i]).norm());
    max_dr = std::max(max_dr, std::abs(a.particles().radius[i] - b.particles().radius[i]));
  }
  CHECK(max_dx < 1e-15);  // same spec (mm -> m of the same numbers), same seed: same packing
  CHECK(max_dr < 1e-18);
  REQUIRE(a.wall_set_count() == b.wall_set_count());
  for (std::size_t k = 0; k < a.wall_set_count(); ++k) {
    CHECK(a.wall_set(k).name == b.wall_set(k).name);
    CHECK(a.wall_set(k).element_count() == b.wall_set(k).element_count());
  }
}

TEST_CASE("rotor.toml adds the 10 mm closed cylinder at 10 rpm") {
  const io::DemScene s = io::read_dem_scene(std::string(THIXODEM_SOURCE_DIR) + "/scenes/dem/rotor.toml");
  REQUIRE(s.walls.size() == 3);
  const dem::WallSet& r = s.walls[2];
  CHECK(r.name == "rotor");
  CHECK(r.containment == dem::Containment::outside);
  CHECK(r.profile.size() == 3);  // bottom disc, mantle, top disc
  CHECK(r.motion.omega_at(1.0) == Approx(10.0 * 2.0 * std::numbers::pi / 60.0).epsilon(1e-15));
}

TEST_CASE("viscometer.toml has an 85 mm beaker and a 32-element rotor with series-1 contacts") {
  const io::DemScene s = io::read_dem_scene(std::string(THIXODEM_SOURCE_DIR) + "/scenes/dem/viscometer.toml");
  REQUIRE(s.walls.size() == 3);
  CHECK(2.0 * s.walls[1].profile[0].rho0 == Approx(0.085).epsilon(1e-15));
  CHECK(s.walls[2].element_count() == 32);
  // paper Table 3 (series 1) and Table 4
  CHECK(s.particle_contact.k_n == 1200.0);
  CHECK(s.particle_contact.k_s == 200.0);
  CHECK(s.particle_contact.friction == 0.2);
  CHECK(s.wall_contact.k_n == 2e6);
  CHECK(s.wall_contact.k_s == 2e6);
  CHECK(s.wall_contact.friction == 0.4);
  CHECK(s.particle_contact.C_n == 0.3);
  CHECK(s.particle_contact.C_s == 0.1);
  CHECK(s.config.dt_s == 0.0);  // automatic: dt_safety x critical
}
