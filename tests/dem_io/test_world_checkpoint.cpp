// World::checkpoint / World::restore (dem/world_checkpoint.hpp): a run of 2N steps against the
// same run stopped after N steps, checkpointed, restored into a FRESH world built from the same
// scene and continued for N steps. The reference is the uninterrupted run; every particle's
// x, v, ω (and the wall loads, the time, the counters) must agree bit for bit, for 1 and
// 2 threads, with a rotating cylinder, a translating floor, list rebuilds and renumberings
// inside the compared window. Plus: a checkpoint that does not fit the world is refused.
#include <catch2/catch.hpp>

#include <cstring>
#include <memory>
#include <string>

#include "dem/world.hpp"
#include "dem/world_checkpoint.hpp"
#include "dem_io_support.hpp"
#include "io/scene_dem.hpp"

using namespace dem_io_test;
using thixodem::dem::Vec3;
using thixodem::dem::World;

namespace {

// ~200 spheres poured (0.3 m/s downwards) into a beaker around a rotating rotor cylinder, onto
// a floor that rises: contacts with every wall kind, moving walls of both kinds, frequent
// renumberings (reorder_interval_steps = 25).
std::string moving_walls_scene(int count = 300, int seed = 5, bool rotor = true) {
  std::string s = R"(name = "checkpoint"
steps = 400
seed = )" + std::to_string(seed) + R"(
reorder_interval_steps = 25

[particles]
count = )" + std::to_string(count) + R"(
r_min_mm = 1.0
r_max_mm = 1.5
density_kg_per_m3 = 2500
region = "annulus"
rho_min_mm = 4.05
rho_max_mm = 19.0
z_min_mm = 0.5
z_max_mm = 30.0
velocity_m_per_s = [-2.0, 0.6, -2.0]

[contact.particle]
k_n_N_per_m = 1000
k_s_N_per_m = 300
C_n = 0.3
C_s = 0.1
friction = 0.4

[contact.wall]
k_n_N_per_m = 1000
k_s_N_per_m = 300
C_n = 0.3
friction = 0.5

[[walls]]
name = "floor"
kind = "plane"
point_mm = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
velocity_mm_per_s = [0.0, 0.0, 20.0]

[[walls]]
name = "beaker"
kind = "cylinder"
side = "inside"
radius_mm = 20.0
z_min_mm = -5.0
z_max_mm = 40.0
)";
  if (rotor)
    s += R"(
[[walls]]
name = "rotor"
kind = "cylinder"
side = "outside"
radius_mm = 4.0
z_min_mm = 2.0
z_max_mm = 35.0
top_cap = true
bottom_cap = true
rpm = 120
)";
  return s;
}

// the cost balance: a restored multi-thread run can only continue bit for bit with ranges
// that do not depend on timings
std::unique_ptr<World> build(const std::string& text, int threads) {
  auto scene = thixodem::io::parse_dem_scene(text, "checkpoint.toml");
  scene.config.balance = thixodem::dem::RangeBalance::cost;
  return thixodem::io::build_dem_world(scene, threads);
}

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Every particle (by persistent id) and every wall set of `a` and `b`, bit for bit.
void require_bit_identical(const World& a, const World& b) {
  REQUIRE(a.step_count() == b.step_count());
  REQUIRE(same_bits(a.time_s(), b.time_s()));
  REQUIRE(a.rebuild_count() == b.rebuild_count());
  REQUIRE(a.reorder_count() == b.reorder_count());
  const auto& pa = a.particles();
  const auto& pb = b.particles();
  REQUIRE(pa.size() == pb.size());
  std::size_t differing = 0;
  for (std::uint32_t id = 0; id < pa.size(); ++id) {
    const std::size_t i = a.index_of(id), j = b.index_of(id);
    if (!same_bits(pa.x[i], pb.x[j]) || !same_bits(pa.v[i], pb.v[j]) || !same_bits(pa.omega[i], pb.omega[j]) ||
        !same_bits(pa.force[i], pb.force[j]))
      ++differing;
  }
  CHECK(differing == 0);
  for (std::size_t k = 0; k < a.wall_set_count(); ++k) {
    CHECK(same_bits(a.wall_state(k).force, b.wall_state(k).force));
    CHECK(same_bits(a.wall_state(k).torque, b.wall_state(k).torque));
    CHECK(same_bits(a.wall_state(k).work, b.wall_state(k).work));
    CHECK(same_bits(a.wall_state(k).angle, b.wall_state(k).angle));
    CHECK(same_bits(a.wall_state(k).offset, b.wall_state(k).offset));
  }
}

// The scene with rolling resistance on every contact (its stored moments must ride along).
std::string with_rolling_resistance(std::string s) {
  for (const char* table : {"[contact.particle]\n", "[contact.wall]\n"}) {
    const auto at = s.find(table);
    REQUIRE(at != std::string::npos);
    s.insert(at + std::string(table).size(), "rolling_friction = 0.3\n");
  }
  return s;
}

// Stopped after `first_steps`, then N more.
void check_restart_is_bit_identical(int threads, std::uint64_t first_steps = 100, bool rolling = false) {
  const std::string text = rolling ? with_rolling_resistance(moving_walls_scene()) : moving_walls_scene();
  constexpr std::uint64_t N = 100;
  const auto uninterrupted = build(text, threads);
  uninterrupted->advance(first_steps + N);

  const auto first = build(text, threads);
  first->advance(first_steps);
  const thixodem::dem::WorldCheckpoint ck = first->checkpoint();
  const auto resumed = build(text, threads);  // a fresh world: its own packing, lists, t = 0
  resumed->restore(ck);
  REQUIRE(resumed->step_count() == first_steps);
  resumed->advance(N);

  // the window after the restart exercised what the checkpoint must carry
  CHECK(resumed->rebuild_count() > ck.rebuilds);
  CHECK(resumed->reorder_count() > ck.reorders);
  CHECK(resumed->contact_stats().particle_particle > 0);
  CHECK(resumed->contact_stats().particle_wall > 0);
  const auto rotor = resumed->find_wall_set("rotor");
  REQUIRE(rotor);
  CHECK(resumed->wall_state(*rotor).contacts > 0);
  CHECK(resumed->wall_state(*rotor).angle > 0.0);
  CHECK(resumed->wall_state(*resumed->find_wall_set("floor")).offset.z() > 0.0);
  require_bit_identical(*uninterrupted, *resumed);
}

}  // namespace

TEST_CASE("a world restored from a checkpoint continues bit-identically on one thread") {
  check_restart_is_bit_identical(1);
}

TEST_CASE("a world restored from a checkpoint continues bit-identically on two threads") {
  check_restart_is_bit_identical(2);
}

TEST_CASE("with rolling resistance: the stored rolling moments are restored, bit-identical on 1 and 2 threads") {
  check_restart_is_bit_identical(1, 100, true);
  check_restart_is_bit_identical(2, 100, true);
}

TEST_CASE("two threads: a checkpoint taken before the second rebuild continues bit-identically") {
  // with several threads the second rebuild renumbers (grouping each range's edge particles,
  // docs/DEM.md §5): decided from the restored rebuild count, so a restart just before it
  // must renumber at the same step
  const auto probe = build(moving_walls_scene(), 2);
  std::uint64_t before_second = 0;
  while (probe->rebuild_count() < 2 && probe->step_count() < 1000) {
    before_second = probe->step_count();
    probe->advance(1);
  }
  REQUIRE(probe->rebuild_count() == 2);
  REQUIRE(before_second >= 1);
  check_restart_is_bit_identical(2, before_second);
}

TEST_CASE("a checkpoint restored on another thread count continues within rounding") {
  const std::string text = moving_walls_scene();
  const auto reference = build(text, 1);
  reference->advance(200);
  const auto first = build(text, 2);
  first->advance(100);
  const auto ck = first->checkpoint();
  const auto resumed = build(text, 1);
  resumed->restore(ck);
  resumed->advance(100);
  REQUIRE(resumed->step_count() == 200);
  // thread counts change only the order of floating-point sums: the runs agree to rounding
  // growth over a few hundred steps of a dense pour (far below a particle radius, 1 mm)
  double worst = 0.0;
  for (std::uint32_t id = 0; id < reference->particles().size(); ++id)
    worst = std::max(worst, (reference->particles().x[reference->index_of(id)] -
                             resumed->particles().x[resumed->index_of(id)]).norm());
  CHECK(worst < 1e-9);
}

TEST_CASE("restore refuses a checkpoint of another particle count another packing or other walls") {
  const auto source = build(moving_walls_scene(), 1);
  source->advance(10);
  const auto ck = source->checkpoint();
  auto message_of = [&](World& w) -> std::string {
    try {
      w.restore(ck);
    } catch (const thixodem::dem::SetupError& e) {
      return e.what();
    }
    return "";
  };
  const auto fewer = build(moving_walls_scene(150), 1);
  const std::string m1 = message_of(*fewer);
  CHECK_THAT(m1, Catch::Contains("300 particles, the world 150"));
  CHECK(fewer->step_count() == 0);  // nothing changed

  const auto other_seed = build(moving_walls_scene(300, 6), 1);
  CHECK_THAT(message_of(*other_seed), Catch::Contains("another packing or scene"));

  const auto no_rotor = build(moving_walls_scene(300, 5, false), 1);
  CHECK_THAT(message_of(*no_rotor), Catch::Contains("3 wall sets, the world 2"));

  // a damaged list (an offset past the entries)
  auto broken = ck;
  broken.pairs.offset.back() += 1;
  const auto target = build(moving_walls_scene(), 1);
  try {
    target->restore(broken);
    FAIL("restore accepted a damaged pair list");
  } catch (const thixodem::dem::SetupError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("pair list: offset ends at"));
  }
}
