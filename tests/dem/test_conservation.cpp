// Conservation and dissipation: a closed cloud conserves momentum; a settling packing only
// loses energy; runs are deterministic.
#include "dem_test_support.hpp"

#include "dem/packing.hpp"
#include "dem/rng.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;


TEST_CASE("closed cloud: linear and angular momentum are conserved through many collisions") {
  const ContactParams p{1200.0, 200.0, 0.3, 0.1, 0.4};
  World w(quiet_config(2e-5, Vec3::Constant(-0.2), Vec3::Constant(0.2)), p, p);
  add_cloud(w, 11);
  w.initialize();
  const Vec3 p0 = total_momentum(w);
  const Vec3 L0 = staggered_angular_momentum(w);
  const double E0 = w.energies().total();
  w.advance(3000);  // 60 ms: every particle collides several times
  REQUIRE(w.energies().total() < 0.9 * E0);  // collisions did happen (and dissipated)
  const double p_scale = [&] {
    double s = 0;
    for (std::size_t i = 0; i < w.particles().size(); ++i)
      s += w.particles().mass[i] * w.particles().v[i].norm();
    return s;
  }();
  CHECK((total_momentum(w) - p0).norm() < 1e-13 * p_scale);
  const Vec3 L1 = staggered_angular_momentum(w);
  CHECK((L1 - L0).norm() < 1e-12 * std::max(L0.norm(), 1e-12));
}

TEST_CASE("settling packing: total energy never grows and decays to rest") {
  const ContactParams pp{1200.0, 200.0, 0.3, 0.1, 0.3};
  const ContactParams pw{1200.0, 200.0, 0.3, 0.1, 0.3};
  WorldConfig c;
  c.dt_s = 5e-5;
  c.threads = 1;
  World w(c, pp, pw);
  for (const auto& s : random_loose_packing(box_packing(200, 1.5e-3, 3.0e-3, 5, 0.015, 0.06)))
    w.add_particle(s.x, s.radius, rho_s1);
  add_box_walls(w, 0.015);
  w.initialize();
  const double E0 = w.energies().total();  // the walls stand still: no work
  const auto [E_end, max_rise] = advance_watching_energy(w, 100, 100);
  const double drop = E0 - E_end;  // potential energy released
  REQUIRE(drop > 0.0);
  // Verlet's energy error is O(dt²) and bounded; dissipation dominates every 5 ms window
  CHECK(max_rise <= 1e-6 * drop);
  CHECK(w.energies().kinetic_translational < 1e-4 * drop);
}

namespace {
std::vector<Vec3> run_cloud(int threads, int steps, StepExtension* extension = nullptr) {
  const ContactParams p{1200.0, 200.0, 0.3, 0.1, 0.4};
  World w(quiet_config(2e-5, Vec3::Constant(-0.2), Vec3::Constant(0.2), threads), p, p);
  add_cloud(w, 3);
  if (extension) w.add_extension(extension);
  w.initialize();
  w.advance(static_cast<std::uint64_t>(steps));
  std::vector<Vec3> x(w.particles().size());
  for (std::size_t i = 0; i < x.size(); ++i) x[w.particles().id[i]] = w.particles().x[i];
  return x;
}
}  // namespace

TEST_CASE("advance(n) (fused reduction + drift) is bit-identical to n calls of step()") {
  // on 1 to 3 threads, and in pieces of 1, 150 and 149 steps (a piece of one step has no fused
  // sweep)
  const ContactParams p{1200.0, 200.0, 0.3, 0.1, 0.4};
  for (int threads = 1; threads <= 3; ++threads) {
    CAPTURE(threads);
    World a(quiet_config(2e-5, Vec3::Constant(-0.2), Vec3::Constant(0.2), threads), p, p);
    World b(quiet_config(2e-5, Vec3::Constant(-0.2), Vec3::Constant(0.2), threads), p, p);
    add_cloud(a, 5);
    add_cloud(b, 5);
    a.initialize();
    b.initialize();
    a.advance(1);
    a.advance(150);
    a.advance(149);
    for (int k = 0; k < 300; ++k) b.step();
    REQUIRE(a.step_count() == b.step_count());
    CHECK(a.time_s() == b.time_s());
    bool same = true;
    for (std::size_t i = 0; i < a.particles().size(); ++i)
      same = same && a.particles().x[i] == b.particles().x[i] && a.particles().v[i] == b.particles().v[i] &&
             a.particles().omega[i] == b.particles().omega[i] && a.particles().force[i] == b.particles().force[i];
    CHECK(same);
    CHECK(a.rebuild_count() == b.rebuild_count());
    CHECK(a.rebuild_count() > 2);  // the pieces crossed list rebuilds
  }
}

TEST_CASE("determinism: bit-identical repeats, and 1 vs 2 threads agree to rounding") {
  const auto a1 = run_cloud(1, 400), b1 = run_cloud(1, 400);
  const auto a2 = run_cloud(2, 400), b2 = run_cloud(2, 400);
  bool same1 = true, same2 = true;
  double max_diff = 0.0;
  for (std::size_t k = 0; k < a1.size(); ++k) {
    same1 = same1 && a1[k] == b1[k];
    same2 = same2 && a2[k] == b2[k];
    max_diff = std::max(max_diff, (a1[k] - a2[k]).norm());
  }
  CHECK(same1);
  CHECK(same2);
  CHECK(max_diff < 1e-12);  // m; chaos has not yet amplified the rounding differences
}

TEST_CASE("more threads than cores: 3 and 5 threads agree with 1 to rounding, repeats bit-identical") {
  // Each thread's range pulls the loads other ranges wrote for its particles (the ghost lists):
  // with several boundaries every particle must still receive each contact exactly once.
  const auto a1 = run_cloud(1, 300);
  for (int threads : {3, 5}) {
    const auto a = run_cloud(threads, 300), b = run_cloud(threads, 300);
    bool same = true;
    double max_diff = 0.0;
    for (std::size_t k = 0; k < a1.size(); ++k) {
      same = same && a[k] == b[k];
      max_diff = std::max(max_diff, (a1[k] - a[k]).norm());
    }
    CHECK(same);
    CHECK(max_diff < 1e-12);
  }
}

namespace {
struct IdleExtension : StepExtension {};  // writes no load: the reduction then sums every buffer
}  // namespace

TEST_CASE("the full reduction with extensions and the own-buffer reduction give the same bits") {
  IdleExtension idle;
  const auto plain = run_cloud(3, 300), with = run_cloud(3, 300, &idle);
  bool same = true;
  for (std::size_t k = 0; k < plain.size(); ++k) same = same && plain[k] == with[k];
  CHECK(same);
}
