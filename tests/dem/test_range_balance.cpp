// The measured balance of the thread ranges (WorldConfig::balance = measured): the rule that
// turns measured pass times into shares (dem/range_balance.hpp), and a World whose ranges move
// while it runs — also between list rebuilds and across a checkpoint — computing the same
// physics as one thread, to rounding; and the default cost balance repeating and restarting
// bit for bit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cstring>
#include <memory>
#include <vector>

#include "dem/range_balance.hpp"
#include "bench/support/standard_scene.hpp"
#include "dem/world.hpp"
#include "dem/world_checkpoint.hpp"

using namespace thixodem::dem;
using namespace thixodem::bench;

TEST_CASE("measured shares: a range twice as fast gets half way to two thirds") {
  const std::array<double, 2> shares{0.5, 0.5}, cost{1000.0, 1000.0}, time_s{1.0, 2.0};
  std::array<double, 2> next{};
  REQUIRE(measured_range_shares(shares, cost, time_s, next));
  CHECK(next[0] == Approx(0.5 * 0.5 + 0.5 * 2.0 / 3.0).epsilon(1e-14));
  CHECK(next[1] == Approx(0.5 * 0.5 + 0.5 * 1.0 / 3.0).epsilon(1e-14));
  CHECK(next[0] + next[1] == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("measured shares: repeated intervals converge to the speed ratio") {
  // three cores whose speeds are 3 : 2 : 1 (cost units per second); each interval measures the
  // time the current shares take
  const std::array<double, 3> speed{3.0, 2.0, 1.0};
  std::vector<double> shares{1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0};
  for (int k = 0; k < 40; ++k) {
    std::array<double, 3> cost{}, time_s{};
    for (std::size_t r = 0; r < 3; ++r) {
      cost[r] = 6000.0 * shares[r];
      time_s[r] = cost[r] / speed[r];
    }
    if (!measured_range_shares(shares, cost, time_s, shares)) break;  // in place
  }
  CHECK(shares[0] == Approx(0.5).margin(0.005));
  CHECK(shares[1] == Approx(1.0 / 3.0).margin(0.005));
  CHECK(shares[2] == Approx(1.0 / 6.0).margin(0.005));
}

TEST_CASE("measured shares: no estimate at all, or no change below min_move, keeps the shares") {
  const std::array<double, 2> shares{0.5, 0.5};
  std::array<double, 2> next{-1.0, -1.0};
  CHECK_FALSE(measured_range_shares(shares, std::array{0.0, 0.0}, std::array{1.0, 1.0}, next));
  CHECK_FALSE(measured_range_shares(shares, std::array{1.0, 1.0}, std::array{0.0, 0.0}, next));
  // speeds 1 : 1.003 move a share by 0.00075 < 0.002
  CHECK_FALSE(measured_range_shares(shares, std::array{1.0, 1.003}, std::array{1.0, 1.0}, next));
  CHECK(next[0] == -1.0);  // untouched
  CHECK(measured_range_shares(shares, std::array{1.0, 1.003}, std::array{1.0, 1.0}, next, 1e-4));
  CHECK_FALSE(measured_range_shares(std::array{1.0}, std::array{1.0}, std::array{1.0},
                                    std::span<double>(next.data(), 1)));  // one range
}

TEST_CASE("measured shares: a range without an estimate counts as average and gets work back") {
  // range 2 is empty (no cost, no time): it is given the mean speed of the others, 1.5
  const std::array<double, 3> shares{0.45, 0.45, 0.10}, cost{1.0, 2.0, 0.0}, time_s{1.0, 1.0, 0.0};
  std::array<double, 3> next{};
  REQUIRE(measured_range_shares(shares, cost, time_s, next));
  CHECK(next[0] == Approx(0.5 * 0.45 + 0.5 * 1.0 / 4.5).epsilon(1e-14));
  CHECK(next[1] == Approx(0.5 * 0.45 + 0.5 * 2.0 / 4.5).epsilon(1e-14));
  CHECK(next[2] == Approx(0.5 * 0.10 + 0.5 * 1.5 / 4.5).epsilon(1e-14));
}

TEST_CASE("measured shares: a stalled thread keeps a floor share") {
  // one core 1000x slower, interval after interval: its share sinks to about 0.1 / n (the floor,
  // then the renormalisation), not to zero
  std::vector<double> shares{0.5, 0.5};
  for (int k = 0; k < 60; ++k) {
    const std::array<double, 2> cost{1000.0 * shares[0], 1000.0 * shares[1]};
    const std::array<double, 2> time_s{cost[0] / 1000.0, cost[1] / 1.0};
    if (!measured_range_shares(shares, cost, time_s, shares)) break;
  }
  CHECK(shares[1] > 0.9 * kMinRangeShareFraction / 2.0);
  CHECK(shares[1] < 1.1 * kMinRangeShareFraction / 2.0);
  CHECK(shares[0] + shares[1] == Approx(1.0).epsilon(1e-12));
}

namespace {
// The standard scene, small: 500 spheres in the beaker on the measured balance reconsidered at
// every step and applied however little the shares move, so that the ranges move at every step
// (two ranges' pass times never stand in exactly the ratio of their costs), between list
// rebuilds too.
std::unique_ptr<World> small_bed(int threads) {
  StandardScene s;
  s.particles = 500;
  WorldConfig c = standard_config(s, threads);
  c.balance = RangeBalance::measured;
  c.balance_interval_steps = 1;
  c.balance_min_move = 0.0;
  auto w = std::make_unique<World>(c, s.contact, s.contact);
  populate_standard_world(*w, s);
  w->initialize();
  return w;
}

// ... landed: the state after 2500 steps of the fall on one thread (computed once)
const WorldCheckpoint& landed() {
  static const WorldCheckpoint ck = [] {
    const auto w = small_bed(1);
    w->advance(2500);
    return w->checkpoint();
  }();
  return ck;
}

std::unique_ptr<World> landed_bed(int threads) {
  auto w = small_bed(threads);
  w->restore(landed());
  return w;
}

double worst_position_difference(const World& a, const World& b) {
  double worst = 0.0;
  for (std::uint32_t id = 0; id < a.particles().size(); ++id)
    worst = std::max(worst, (a.particles().x[a.index_of(id)] - b.particles().x[b.index_of(id)]).norm());
  return worst;
}
}  // namespace

TEST_CASE("measured balance: moving ranges compute the one-thread physics to rounding") {
  const auto one = landed_bed(1);
  const auto two = landed_bed(2);
  REQUIRE(two->contact_stats().particle_particle > 200);
  one->advance(300);
  const std::uint64_t rebuilds_before = two->rebuild_count();
  two->advance(300);
  INFO("rebalances " << two->rebalance_count() << ", rebuilds " << two->rebuild_count() - rebuilds_before);
  CHECK(two->rebalance_count() > two->rebuild_count() - rebuilds_before);  // between rebuilds too
  CHECK(one->rebalance_count() == 0);
  REQUIRE(two->range_shares().size() == 2);
  CHECK(two->range_shares()[0] + two->range_shares()[1] == Approx(1.0).epsilon(1e-12));
  CHECK(worst_position_difference(*one, *two) < 1e-9);  // m
}

TEST_CASE("measured balance: a restored checkpoint goes on from the ranges it stored") {
  const auto first = landed_bed(2);
  first->advance(150);
  const WorldCheckpoint ck = first->checkpoint();
  const auto resumed = small_bed(2);
  resumed->restore(ck);
  // the restored ranges' cost shares: those of the run that wrote them, to one particle's cost
  for (std::size_t r = 0; r < 2; ++r)
    CHECK(resumed->range_shares()[r] == Approx(first->range_shares()[r]).margin(0.02));
  const auto one = landed_bed(1);
  one->advance(300);
  resumed->advance(150);
  CHECK(worst_position_difference(*one, *resumed) < 1e-9);
}

TEST_CASE("cost balance, the default: two threads repeat bit for bit and restart bit for bit") {
  REQUIRE(WorldConfig{}.balance == RangeBalance::cost);
  StandardScene s;
  s.particles = 500;
  auto run = [&](std::uint64_t steps) {
    auto w = std::make_unique<World>(standard_config(s, 2), s.contact, s.contact);  // default balance
    populate_standard_world(*w, s);
    w->initialize();
    w->advance(steps);
    return w;
  };
  const auto a = run(1200), b = run(1200);
  REQUIRE(a->threads() == 2);
  CHECK(a->rebalance_count() == 0);
  CHECK(a->range_shares() == std::vector<double>{0.5, 0.5});
  CHECK(std::memcmp(a->particles().x.data(), b->particles().x.data(), a->particles().size() * sizeof(Vec3)) == 0);
  CHECK(std::memcmp(a->particles().v.data(), b->particles().v.data(), a->particles().size() * sizeof(Vec3)) == 0);
  // a checkpoint after 700 steps, restored into a fresh world, continues to the same bits
  const auto c = run(700);
  const WorldCheckpoint ck = c->checkpoint();
  auto d = std::make_unique<World>(standard_config(s, 2), s.contact, s.contact);
  populate_standard_world(*d, s);
  d->initialize();
  d->restore(ck);
  d->advance(500);
  CHECK(d->step_count() == a->step_count());
  CHECK(std::memcmp(a->particles().x.data(), d->particles().x.data(), a->particles().size() * sizeof(Vec3)) == 0);
  CHECK(std::memcmp(a->particles().omega.data(), d->particles().omega.data(), a->particles().size() * sizeof(Vec3)) == 0);
}
