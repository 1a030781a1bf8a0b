// The per-step functions the engine calls in its loops must not allocate (no per-contact
// allocation). Global operator new is replaced in this test executable to count
// allocations; the count is read around loops that contain no Catch2 macro.
#include "bond_test_support.hpp"
#include "clump_test_support.hpp"
#include "engine_test_support.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <limits>
#include <random>

namespace {
std::atomic<long> allocations{0};
}

void* operator new(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
// the nothrow and array forms too (Catch2 registers its test cases with new(std::nothrow)):
// every form is replaced, so memory never crosses between these and a sanitizer's own
// allocator (ASan: alloc-dealloc-mismatch, operator new vs free)
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& t) noexcept { return operator new(size, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace thixodem::dem;

TEST_CASE("bond and clump per-step functions allocate nothing") {
  const BondLaw law = bond_test::series1_law();
  const Eigen::Vector3d n = bond_test::oblique_normal();
  BondState bond = create_bond(0, 1, 1.5e-3, 2e-3, n, 0.0, law);
  ClumpBody body =
      merge_into_clump(clump_test::cross_of_seven(Eigen::Vector3d::Zero(), clump_test::tilt()));
  body.L = Eigen::Vector3d(1e-9, 2e-9, -1e-9);
  const Eigen::Matrix3d R0 = clump_rotation(body);
  double sink = 0.0;
  const long before = allocations.load();
  for (int k = 0; k < 1000; ++k) {
    const BondKinematics kin = bond_test::pair_kinematics(
        n, 1.5e-3, 2e-3, Eigen::Vector3d::Zero(), Eigen::Vector3d(1e-6, 0, 1e-7),
        Eigen::Vector3d(0, 0.1, 0), Eigen::Vector3d(0.2, 0, 0), 1e-5);
    const BondLoad load = step_bond(bond, law, kin);
    sink += load.force_j.norm() + static_cast<double>(bond_break_mode(bond, law)) +
            bond_stress(bond, law).sigma_ratio + bond_elastic_energy(bond, law);
    clump_clear_loads(body);
    clump_add_contact_force(body, body.x_com + Eigen::Vector3d(1e-3, 0, 0),
                            Eigen::Vector3d(0, 1e-6, 0));
    clump_add_member_load(body, body.x_com, Eigen::Vector3d(0, 0, -1e-5), Eigen::Vector3d::Zero());
    clump_half_kick(body, 0.5e-5);
    clump_drift(body, 1e-5);
    clump_half_kick(body, 0.5e-5);
    sink += clump_member_position(body, R0, 3).norm() + clump_kinetic_energy(body) +
            clump_omega(body).norm();
  }
  const long during = allocations.load() - before;
  CHECK(during == 0);
  CHECK(sink > 0.0);
}

TEST_CASE("division-free break test agrees with the stresses of bond_stress") {
  const BondLaw law = bond_test::series1_law();
  const Eigen::Vector3d n = bond_test::oblique_normal();
  BondState b = create_bond(0, 1, 1.5e-3, 3e-3, n, 0.0, law);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0, tensile = 0, shear = 0;
  for (int k = 0; k < 20000; ++k) {
    // loads spread around the break values so that both outcomes occur for each criterion
    b.F_n = 1.2 * u(rng) * law.sigma_c * b.area;
    b.M_s = 0.6 * law.sigma_c * b.I / b.radius * u(rng) * bond_test::perpendicular_to(n);
    b.F_s = 0.7 * law.tau_c * b.area * u(rng) * n.cross(bond_test::perpendicular_to(n));
    b.M_n = 0.7 * u(rng) * law.tau_c * b.J / b.radius;
    const BondStress s = bond_stress(b, law);
    const auto mode = static_cast<unsigned>(bond_break_mode(b, law));
    REQUIRE(static_cast<unsigned>(s.mode) == mode);
    if (std::abs(s.sigma_ratio - 1.0) < 1e-12 || std::abs(s.tau_ratio - 1.0) < 1e-12) continue;
    REQUIRE(((mode & 1U) != 0) == (s.sigma >= law.sigma_c));
    REQUIRE(((mode & 2U) != 0) == (s.tau >= law.tau_c));
    tensile += (mode & 1U) != 0 ? 1 : 0;
    shear += (mode & 2U) != 0 ? 1 : 0;
    ++checked;
  }
  CHECK(checked > 19000);
  CHECK(tensile > 1000);
  CHECK(tensile < 19000);
  CHECK(shear > 1000);
  CHECK(shear < 19000);
}

TEST_CASE("the bond pass without roots agrees with bond_break_mode away from the threshold") {
  const BondLaw law = bond_test::series1_law();
  const Eigen::Vector3d n = bond_test::oblique_normal();
  BondState b = create_bond(0, 1, 1.5e-3, 3e-3, n, 0.0, law);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int agree = 0, fired = 0;
  for (int k = 0; k < 20000; ++k) {
    b.F_n = 1.2 * u(rng) * law.sigma_c * b.area;
    b.M_s = 0.6 * law.sigma_c * b.I / b.radius * u(rng) * bond_test::perpendicular_to(n);
    b.F_s = 0.7 * law.tau_c * b.area * u(rng) * n.cross(bond_test::perpendicular_to(n));
    b.M_n = 0.7 * u(rng) * law.tau_c * b.J / b.radius;
    const BondStress s = bond_stress(b, law);
    if (std::abs(s.sigma_ratio - 1.0) < 1e-12 || std::abs(s.tau_ratio - 1.0) < 1e-12) continue;
    REQUIRE(bond_meets_strength(b, law) == (bond_break_mode(b, law) != BreakMode::none));
    fired += bond_meets_strength(b, law) ? 1 : 0;
    ++agree;
  }
  CHECK(agree > 19000);
  CHECK(fired > 2000);
  CHECK(fired < 18000);
  BondLaw unbreakable = law;
  unbreakable.sigma_c = unbreakable.tau_c = std::numeric_limits<double>::infinity();
  CHECK_FALSE(bond_meets_strength(b, unbreakable));
}

TEST_CASE("engine: the bond network's and the clumps' step hooks allocate nothing once running") {
  BondLaw law = bond_test::series1_law();
  law.sigma_c = law.tau_c = std::numeric_limits<double>::infinity();
  World w(engine_test::pile_config(1), engine_test::bench_contact(), engine_test::bench_contact());
  engine_test::add_lattice_block(w, 5, 5, 3, 1e-3, 2);
  BondNetwork net(law);
  ClumpSystem clumps;
  w.set_bonded_law(&net);
  w.add_extension(&clumps);
  w.initialize();
  REQUIRE(bond_all_touching_pairs(w, net) > 100);
  const std::vector<std::uint32_t> a{0, 1, 2}, b{10, 11};
  clumps.merge(w, a);
  clumps.merge(w, b);
  w.advance(20);
  const long before = allocations.load();
  for (int k = 0; k < 200; ++k) {
    clumps.after_drift(w);
    net.begin_contact_pass(w, 1);  // the bonded law's per-step bookkeeping before the pass
    clumps.after_kick(w);
    net.end_of_step(w);
  }
  const long during = allocations.load() - before;
  CHECK(during == 0);
  CHECK(net.size() > 100);
}

TEST_CASE("engine: steps with the bonds evaluated in the contact pass allocate nothing between rebuilds") {
  BondLaw law = bond_test::series1_law();
  law.sigma_c = law.tau_c = std::numeric_limits<double>::infinity();
  World w(engine_test::pile_config(1), engine_test::bench_contact(), engine_test::bench_contact());
  engine_test::add_lattice_block(w, 5, 5, 3, 1e-3, 2);
  BondNetwork net(law);
  ClumpSystem clumps;
  w.set_bonded_law(&net);
  w.add_extension(&clumps);
  w.initialize();
  REQUIRE(w.bonded_law() == &net);
  REQUIRE(bond_all_touching_pairs(w, net) > 100);
  const std::vector<std::uint32_t> a{0, 1, 2};
  clumps.merge(w, a);
  w.advance(20);
  int quiet_steps = 0;
  long during = 0;
  for (int k = 0; k < 200; ++k) {
    const std::uint64_t rebuilds = w.rebuild_count();
    const long before = allocations.load();
    w.step();
    if (w.rebuild_count() != rebuilds) continue;  // a rebuild may size its lists
    during += allocations.load() - before;
    ++quiet_steps;
  }
  CHECK(quiet_steps > 100);
  CHECK(during == 0);
  CHECK(net.size() > 100);
}
