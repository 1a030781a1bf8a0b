// Bad input is refused before the first step with a SetupError whose message names the
// culprit (dem/errors.hpp; the command line maps it to exit status 2), and a NaN/Inf in a
// particle state is caught within the step it appears in, with a SimulationError naming the
// particle (persistent id) and the step, and listing its last contacts.
#include <catch2/catch.hpp>

#include <limits>
#include <string>

#include "physics_support.hpp"

using namespace dem_physics;
using thixodem::dem::Containment;
using thixodem::dem::make_cylinder;
using thixodem::dem::make_plane;
using thixodem::dem::SetupError;
using thixodem::dem::SimulationError;

namespace {

const ContactParams good{1200.0, 200.0, 0.3, 0.1, 0.2};
constexpr double rho = 2743.0;

// Three well separated spheres above a floor; particle 1 can be spoiled by the caller.
void three_spheres(World& w, double r1 = 2e-3, double rho1 = rho) {
  w.add_particle(Vec3(0.0, 0.0, 0.01), 2e-3, rho);
  w.add_particle(Vec3(0.01, 0.0, 0.01), r1, rho1);
  w.add_particle(Vec3(0.02, 0.0, 0.01), 2e-3, rho);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
}

// The SetupError message of initialize(), or "" when none was thrown.
std::string setup_error(World& w) {
  try {
    w.initialize();
  } catch (const SetupError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("bad input: zero or negative or non-finite radius and density are refused naming the particle") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double r : {0.0, -1e-3, nan}) {
    World w(WorldConfig{}, good, good);
    three_spheres(w, r);
    const std::string msg = setup_error(w);
    INFO("radius " << r << ": " << msg);
    CHECK(has(msg, "particle 1"));
    CHECK(has(msg, "radius"));
  }
  for (double d : {0.0, -2743.0, std::numeric_limits<double>::infinity()}) {
    World w(WorldConfig{}, good, good);
    three_spheres(w, 2e-3, d);
    const std::string msg = setup_error(w);
    INFO("density " << d << ": " << msg);
    CHECK(has(msg, "particle 1"));
    CHECK(has(msg, "density"));
  }
}

TEST_CASE("bad input: zero or negative stiffness and damping out of range are refused naming the law") {
  struct Case {
    ContactParams p;
    const char* field;
  };
  const Case cases[] = {{{0.0, 200.0, 0.3, 0.1, 0.2}, "k_n"},   {{-5.0, 200.0, 0.3, 0.1, 0.2}, "k_n"},
                        {{1200.0, 0.0, 0.3, 0.1, 0.2}, "k_s"},  {{1200.0, -1.0, 0.3, 0.1, 0.2}, "k_s"},
                        {{1200.0, 200.0, -0.1, 0.1, 0.2}, "C_n"}, {{1200.0, 200.0, 1.0, 0.1, 0.2}, "C_n"},
                        {{1200.0, 200.0, 0.3, -0.1, 0.2}, "C_s"}, {{1200.0, 200.0, 0.3, 0.1, -0.2}, "friction"}};
  for (const Case& k : cases) {
    {
      World w(WorldConfig{}, k.p, good);  // particle-particle law
      three_spheres(w);
      const std::string msg = setup_error(w);
      INFO(msg);
      CHECK(has(msg, "particle-particle"));
      CHECK(has(msg, k.field));
    }
    {
      World w(WorldConfig{}, good, k.p);  // default particle-wall law
      three_spheres(w);
      const std::string msg = setup_error(w);
      INFO(msg);
      CHECK(has(msg, "particle-wall"));
      CHECK(has(msg, k.field));
    }
    {
      World w(WorldConfig{}, good, good);  // a wall set's own law
      three_spheres(w);
      auto side = make_plane("side", Vec3(-0.01, 0, 0), Vec3::UnitX());
      side.params = k.p;
      w.add_wall_set(side);
      const std::string msg = setup_error(w);
      INFO(msg);
      CHECK(has(msg, "'side'"));
      CHECK(has(msg, k.field));
    }
  }
}

TEST_CASE("bad input: initial overlap beyond the tolerance is refused naming both particles") {
  WorldConfig c;  // tolerance 1e-3 of the smaller radius
  {
    World w(c, good, good);
    three_spheres(w);
    w.add_particle(Vec3(0.02 + 4e-3 - 2.2e-6, 0.0, 0.01), 2e-3, rho);  // 1.1e-3 r into particle 2
    const std::string msg = setup_error(w);
    INFO(msg);
    CHECK(has(msg, "particles 2 and 3"));
    CHECK(has(msg, "overlap"));
  }
  {
    World w(c, good, good);
    three_spheres(w);
    w.add_particle(Vec3(0.02 + 4e-3 - 1.8e-6, 0.0, 0.01), 2e-3, rho);  // 0.9e-3 r: accepted
    CHECK(setup_error(w).empty());
  }
  {
    World w(c, good, good);  // deep in the floor
    three_spheres(w);
    w.add_particle(Vec3(0.04, 0.0, 1e-3), 2e-3, rho);
    const std::string msg = setup_error(w);
    INFO(msg);
    CHECK(has(msg, "particle 3"));
    CHECK(has(msg, "'floor'"));
  }
}

TEST_CASE("bad input: a particle outside the walls that contain it is refused naming it and the wall") {
  {
    World w(WorldConfig{}, good, good);  // below the floor plane
    three_spheres(w);
    w.add_particle(Vec3(0.03, 0.0, -0.01), 2e-3, rho);
    const std::string msg = setup_error(w);
    INFO(msg);
    CHECK(has(msg, "particle 3"));
    CHECK(has(msg, "outside"));
    CHECK(has(msg, "'floor'"));
  }
  {
    World w(WorldConfig{}, good, good);  // outside a beaker (cylinder, particles inside)
    w.add_particle(Vec3(0.0, 0.0, 0.01), 2e-3, rho);
    w.add_particle(Vec3(0.03, 0.0, 0.01), 2e-3, rho);  // ρ = 30 mm > R = 20 mm
    w.add_wall_set(make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), 0.02, 0.0, 0.05, true, false,
                                 Containment::inside));
    const std::string msg = setup_error(w);
    INFO(msg);
    CHECK(has(msg, "particle 1"));
    CHECK(has(msg, "'beaker'"));
  }
  {
    World w(WorldConfig{}, good, good);  // inside a pillar (cylinder, particles outside)
    w.add_particle(Vec3(0.03, 0.0, 0.01), 2e-3, rho);
    w.add_particle(Vec3(0.001, 0.0, 0.02), 2e-3, rho);  // in the pillar
    w.add_wall_set(make_cylinder("pillar", Vec3::Zero(), Vec3::UnitZ(), 0.005, 0.0, 0.05, true, true,
                                 Containment::outside));
    const std::string msg = setup_error(w);
    INFO(msg);
    CHECK(has(msg, "particle 1"));
    CHECK(has(msg, "'pillar'"));
  }
}

TEST_CASE("faults: NaN or Inf injected in a particle state is caught in the same step naming particle and step") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  // A small pile so that the spoiled particle has contacts to list.
  auto make = [](World& w) {
    w.add_particle(Vec3(0.0, 0.0, 2e-3), 2e-3, rho);
    w.add_particle(Vec3(0.0, 0.0, 6e-3 - 1e-6), 2e-3, rho);  // resting on particle 0
    w.add_particle(Vec3(0.01, 0.0, 2e-3), 2e-3, rho);
    w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  };
  struct Injection {
    const char* what;
    int field;  // 0 x, 1 v, 2 omega
    double value;
  };
  for (const Injection& inj : {Injection{"x NaN", 0, nan}, Injection{"v Inf", 1, inf},
                               Injection{"omega NaN", 2, nan}, Injection{"v -Inf", 1, -inf}}) {
    World w(WorldConfig{}, good, good);
    make(w);
    w.initialize();
    w.advance(37);
    Particles& p = w.particles();
    const std::uint32_t i = w.index_of(1);
    (inj.field == 0 ? p.x[i] : inj.field == 1 ? p.v[i] : p.omega[i]).y() = inj.value;
    try {
      w.step();
      FAIL(inj.what << ": not detected in the step it was injected before");
    } catch (const SimulationError& e) {
      const std::string msg = e.what();
      INFO(inj.what << ": " << msg);
      CHECK(e.particle_id() == 1);
      CHECK(e.step() == 38);
      CHECK(has(msg, "particle 1"));
      CHECK(has(msg, "step 38"));
      CHECK(has(e.details(), "last contacts"));
      CHECK(has(e.details(), "particle id 0"));  // its contact partner below
    }
  }
}

TEST_CASE("faults: NaN appearing inside a step through an extension is caught at that step") {
  // A spoiled force (e.g. from a coupling layer) enters the kick; detected before the step ends.
  struct Spoiler final : StepExtension {
    std::uint64_t at = 0;
    void add_forces(World& w, thixodem::dem::ForceBuffers& b) override {
      if (w.step_count() == at) b.force[0][w.index_of(2)].x() = std::numeric_limits<double>::quiet_NaN();
    }
  } spoiler;
  spoiler.at = 120;
  World w(WorldConfig{}, good, good);
  w.add_particle(Vec3(0.0, 0.0, 2e-3), 2e-3, rho);
  w.add_particle(Vec3(0.01, 0.0, 2e-3), 2e-3, rho);
  w.add_particle(Vec3(0.02, 0.0, 2e-3), 2e-3, rho);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.add_extension(&spoiler);
  w.initialize();
  try {
    w.advance(1000);
    FAIL("a NaN force was not detected");
  } catch (const SimulationError& e) {
    INFO(e.what());
    CHECK(e.particle_id() == 2);
    CHECK(e.step() == 120);
    CHECK(w.step_count() == 120);
  }
}
