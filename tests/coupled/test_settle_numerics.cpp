// The settling's own wall law and time step ([settle.contact.wall], [settle] dt_safety): tests
// that differ only in the test's walls or step share one settled packing (one cache entry, the
// same positions bit for bit) and run with their own numerics afterwards.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "driver/settle_cache.hpp"
#include "driver/viscometer_sample.hpp"
#include "io/input_error.hpp"
#include "io/scene_coupled.hpp"

using namespace thixodem;

namespace {

std::string scene_text(const std::string& cache_dir, double test_wall_k, const std::string& settle_extra) {
  return R"(test = "viscometer"
series = 1
rest_min = [0]
seed = 5
threads = 1
[sample]
particles = 200
[beaker]
inner_diameter_mm = 40
[rotor]
diameter_mm = 16
immersion_mm = 6
[contact.wall]
k_n_N_per_m = )" + std::to_string(test_wall_k) + R"(
k_s_N_per_m = )" + std::to_string(test_wall_k) + R"(
[protocol]
rpm = [10]
[dem]
dt_safety = 0.1
density_scale = 10
[settle]
min_s = 0.1
max_s = 0.6
cache_dir = ")" + cache_dir + "\"\n" + settle_extra;
}

const std::string pinned = R"(dt_safety = 0.2
[settle.contact.wall]
k_n_N_per_m = 2e3
k_s_N_per_m = 2e3
)";

struct Settled {
  std::unique_ptr<dem::World> world;
  driver::CachedSettle cached;
};

Settled settle_scene(const io::CoupledScene& s) {
  Settled out;
  driver::ViscometerGeometry g;
  out.world = driver::build_viscometer_world(s, g);
  out.world->initialize();
  out.cached = driver::settle_with_cache(*out.world, s, nullptr, nullptr);
  return out;
}

}  // namespace

TEST_CASE("settle numerics: tests that differ only in their walls share one settled packing and keep their own walls and step") {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("thixodem-settle-numerics-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const io::CoupledScene soft = io::parse_coupled_scene(scene_text(dir.string(), 2e4, pinned), "soft.toml");
  const io::CoupledScene stiff = io::parse_coupled_scene(scene_text(dir.string(), 2e5, pinned), "stiff.toml");
  const io::CoupledScene own = io::parse_coupled_scene(scene_text(dir.string(), 2e4, ""), "own.toml");
  REQUIRE(soft.settle.wall_contact.has_value());
  CHECK(soft.settle.wall_contact->k_n == 2e3);
  CHECK(soft.settle.wall_contact->friction == soft.wall_contact.friction);  // unset keys: the test's
  CHECK(*soft.settle.dt_safety == 0.2);
  CHECK(driver::settle_cache_key(soft, 1) == driver::settle_cache_key(stiff, 1));
  CHECK(driver::settle_cache_key(soft, 1) != driver::settle_cache_key(own, 1));

  const Settled a = settle_scene(soft);
  CHECK_FALSE(a.cached.from_cache);
  const Settled b = settle_scene(stiff);
  CHECK(b.cached.from_cache);
  const auto& pa = a.world->particles();
  const auto& pb = b.world->particles();
  REQUIRE(pa.size() == pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) REQUIRE(pa.x[i] == pb.x[i]);

  // after the settling: each test's own walls, and an automatic step at its own safety fraction
  for (const Settled* s : {&a, &b}) {
    CHECK(s->world->dt_safety() == 0.1);
    CHECK(s->world->time_step().automatic);
    CHECK(s->world->dt_s() == Approx(0.1 * s->world->time_step().dt_crit_s).epsilon(1e-12));
  }
  CHECK(a.world->wall_params().k_n == 2e4);
  CHECK(b.world->wall_params().k_n == 2e5);
  CHECK(b.world->dt_s() < a.world->dt_s());  // stiffer walls, smaller critical step

  // without [settle]'s own numerics the settling runs with the test's: another packing
  const Settled c = settle_scene(own);
  CHECK_FALSE(c.cached.from_cache);
  CHECK(c.world->wall_params().k_n == 2e4);
  bool differs = false;
  for (std::size_t i = 0; i < pa.size(); ++i) differs = differs || c.world->particles().x[i] != pa.x[i];
  CHECK(differs);
  std::filesystem::remove_all(dir);
}

TEST_CASE("settle numerics: scenes that differ only in rolling resistance share one packing settled without it") {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("thixodem-settle-rolling-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  auto with_rolling = [&](const std::string& mu_r) {
    std::string t = scene_text(dir.string(), 2e4, "");
    t += "[contact.particle]\nrolling_friction = " + mu_r + "\n";
    return t;
  };
  const io::CoupledScene none = io::parse_coupled_scene(scene_text(dir.string(), 2e4, ""), "none.toml");
  const io::CoupledScene low = io::parse_coupled_scene(with_rolling("0.1"), "low.toml");
  std::string t_high = with_rolling("0.4");
  t_high.replace(t_high.find("[contact.wall]\n"), 15, "[contact.wall]\nrolling_friction = 0.2\n");
  const io::CoupledScene high = io::parse_coupled_scene(t_high, "high.toml");
  CHECK(low.particle_contact.rolling_friction == 0.1);
  CHECK(high.wall_contact.rolling_friction == 0.2);
  CHECK(driver::settle_cache_key(none, 1) == driver::settle_cache_key(low, 1));
  CHECK(driver::settle_cache_key(low, 1) == driver::settle_cache_key(high, 1));
  const Settled a = settle_scene(low);
  CHECK_FALSE(a.cached.from_cache);
  const Settled b = settle_scene(high);
  CHECK(b.cached.from_cache);
  const Settled c = settle_scene(none);
  CHECK(c.cached.from_cache);
  for (std::size_t i = 0; i < a.world->particles().size(); ++i) {
    REQUIRE(a.world->particles().x[i] == b.world->particles().x[i]);
    REQUIRE(a.world->particles().x[i] == c.world->particles().x[i]);
  }
  // each world has its own scene's law again after the settling
  CHECK(a.world->particle_params().rolling_friction == 0.1);
  CHECK(a.world->wall_params().rolling_friction == 0.0);
  CHECK(b.world->particle_params().rolling_friction == 0.4);
  CHECK(b.world->wall_params().rolling_friction == 0.2);
  CHECK(c.world->particle_params().rolling_friction == 0.0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("settle numerics bad input: the settling's dt_safety and wall law are checked like the test's") {
  auto error_for = [](const std::string& extra) -> io::InputError {
    try {
      io::parse_coupled_scene(scene_text("/tmp", 2e4, extra), "bad.toml");
    } catch (const io::InputError& e) {
      return e;
    }
    FAIL("accepted: " << extra);
    throw std::logic_error("unreachable");
  };
  const io::InputError e1 = error_for("dt_safety = 1.5\n");
  CHECK(e1.key() == "settle.dt_safety");
  CHECK(std::string(e1.what()).find("(0, 1]") != std::string::npos);
  const io::InputError e2 = error_for("[settle.contact.wall]\nk_n_N_per_m = -1\n");
  CHECK(e2.key() == "settle.contact.wall.k_n_N_per_m");
  const io::InputError e3 = error_for("[settle.contact.particle]\nk_n_N_per_m = 1\n");
  CHECK(e3.key() == "settle.contact.particle");  // only the walls are a shortcut to pin
}
