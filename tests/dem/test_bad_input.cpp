// Bad input is refused before the first step with a message that names the culprit; a NaN in
// the state is caught within one step with a diagnostic.
#include "dem_test_support.hpp"

#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;

namespace {
const ContactParams kP{1200.0, 200.0, 0.3, 0.1, 0.2};

World beaker_world(double dt = 1e-5) {
  WorldConfig c;
  c.dt_s = dt;
  c.threads = 1;
  World w(c, kP, kP);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.add_wall_set(make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), 0.02, 0.0, 0.05, false,
                               false, Containment::inside));
  return w;
}
}  // namespace

TEST_CASE("bad input: overlapping initial particles beyond the tolerance") {
  World w = beaker_world();
  w.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
  w.add_particle(Vec3(3.9e-3, 0, 0.01), 2e-3, rho_s1);  // 0.1 mm = 5 % of r
  CHECK_THROWS_WITH(w.initialize(), Catch::Contains("particles 0 and 1 overlap"));
  World ok = beaker_world();
  ok.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
  ok.add_particle(Vec3(3.9999e-3, 0, 0.01), 2e-3, rho_s1);  // 1e-7 m < 1e-3 r: within tolerance
  CHECK_NOTHROW(ok.initialize());
}

TEST_CASE("bad input: a particle outside the walls that contain it") {
  World w = beaker_world();
  w.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
  w.add_particle(Vec3(0.03, 0, 0.01), 2e-3, rho_s1);  // outside the 20 mm beaker
  CHECK_THROWS_WITH(w.initialize(), Catch::Contains("outside wall 'beaker'"));
  World below = beaker_world();
  below.add_particle(Vec3(0, 0, -0.01), 2e-3, rho_s1);  // under the floor
  CHECK_THROWS_WITH(below.initialize(), Catch::Contains("outside wall 'floor'"));
  World into = beaker_world();
  into.add_particle(Vec3(0, 0, 1e-3), 2e-3, rho_s1);  // half sunk into the floor
  CHECK_THROWS_WITH(into.initialize(), Catch::Contains("overlaps wall 'floor'"));
}

TEST_CASE("bad input: zero or negative radius, density, stiffness") {
  {
    World w = beaker_world();
    w.add_particle(Vec3(0, 0, 0.01), 0.0, rho_s1);
    CHECK_THROWS_WITH(w.initialize(), Catch::Contains("radius"));
  }
  {
    World w = beaker_world();
    w.add_particle(Vec3(0, 0, 0.01), 2e-3, -1.0);
    CHECK_THROWS_WITH(w.initialize(), Catch::Contains("density"));
  }
  {
    WorldConfig c;
    World w(c, ContactParams{0.0, 200.0, 0.3, 0.1, 0.2}, kP);
    w.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
    CHECK_THROWS_WITH(w.initialize(), Catch::Contains("k_n"));
  }
  {
    WorldConfig c;
    World w(c, kP, ContactParams{1200.0, -5.0, 0.3, 0.1, 0.2});
    w.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
    w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    CHECK_THROWS_WITH(w.initialize(), Catch::Contains("particle-wall contact: k_s"));
  }
  {
    World w = beaker_world();
    CHECK_THROWS_WITH(w.initialize(), Catch::Contains("no particles"));
  }
}

TEST_CASE("bad input: a time step above the critical one is refused with the limit") {
  World w = beaker_world(1e-3);
  w.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
  CHECK_THROWS_AS(w.initialize(), SetupError);
  World w2 = beaker_world(1e-3);
  w2.add_particle(Vec3(0, 0, 0.01), 2e-3, rho_s1);
  try {
    w2.initialize();
  } catch (const SetupError& e) {
    const std::string m = e.what();
    CHECK(m.find("above the critical step") != std::string::npos);
    CHECK(m.find("dt/dt_crit") != std::string::npos);
    CHECK(m.find("particle-wall") != std::string::npos);  // which contact limits it
  }
}

TEST_CASE("a NaN in a particle state stops the run within one step, naming particle and step") {
  World w = beaker_world();
  for (int k = 0; k < 5; ++k) w.add_particle(Vec3(0.005 * (k - 2), 0, 0.002 - 1e-7), 2e-3, rho_s1);
  w.initialize();
  w.advance(10);
  const std::size_t bad = w.index_of(3);
  w.particles().v[bad].x() = std::numeric_limits<double>::quiet_NaN();
  try {
    w.step();
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    CHECK(e.step() == 11);
    CHECK(e.particle_id() == 3);
    const std::string m = e.what();
    CHECK(m.find("particle 3") != std::string::npos);
    CHECK(m.find("last contacts") != std::string::npos);
    CHECK(m.find("wall 'floor'") != std::string::npos);  // it was resting on the floor
  }
}

TEST_CASE("a NaN is caught within one step inside advance() too (fused sweep)") {
  World w = beaker_world();
  for (int k = 0; k < 5; ++k) w.add_particle(Vec3(0.005 * (k - 2), 0, 0.002 - 1e-7), 2e-3, rho_s1);
  w.initialize();
  w.advance(10);
  w.particles().omega[w.index_of(1)].z() = std::numeric_limits<double>::quiet_NaN();
  try {
    w.advance(50);
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    CHECK(e.step() == 11);
    CHECK(e.particle_id() == 1);
  }
}

TEST_CASE("the NaN diagnostic names the particle it was born in, not its contact partners") {
  // a stack of two spheres on the floor: a NaN spin in the upper one reaches the lower one's
  // contact force in the same step; the lower one has the smaller index
  World w = beaker_world();
  w.add_particle(Vec3(0, 0, 0.002 - 1e-7), 2e-3, rho_s1);
  w.add_particle(Vec3(0, 0, 0.006 - 3e-7), 2e-3, rho_s1);
  w.initialize();
  w.advance(20);
  w.particles().omega[w.index_of(1)].x() = std::numeric_limits<double>::quiet_NaN();
  try {
    w.step();
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    CHECK(e.particle_id() == 1);
    CHECK(std::string(e.what()).find("particle 1 ") != std::string::npos);
  }
}

TEST_CASE("an Inf force (exploding contact) is caught the same way") {
  World w = beaker_world();
  w.add_particle(Vec3(0, 0, 0.0021), 2e-3, rho_s1);
  w.initialize();
  w.particles().x[0].z() = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(w.step(), SimulationError);
}
