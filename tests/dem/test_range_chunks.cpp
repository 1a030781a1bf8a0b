// The chunks of the threads' particle ranges (dem/range_chunks.hpp): every chunk handed out
// exactly once however many threads ask, own range first and from the front, the others' from
// the back; the cut; and the list build on them giving the same lists whatever the threads and
// ranges.
#include "dem_test_support.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <vector>

#include "dem/neighbor_grid.hpp"
#include "dem/packing.hpp"
#include "dem/range_chunks.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;

namespace {
// The chunks cover [0, n) in order, without gaps, none empty.
void check_cover(const RangeChunks& c, std::size_t n) {
  REQUIRE(c.count() >= 1);
  CHECK(c.begin(0) == 0);
  CHECK(c.end(c.count() - 1) == n);
  for (std::size_t k = 0; k < c.count(); ++k) {
    CHECK(c.begin(k) < c.end(k));
    if (k + 1 < c.count()) CHECK(c.end(k) == c.begin(k + 1));
  }
}
}  // namespace

TEST_CASE("range chunks: each range cut from large to small and never across its bounds") {
  const std::array<std::uint32_t, 3> bounds{0, 3000, 4000};
  RangeChunks c;
  c.reset(bounds, 4000, 2);
  check_cover(c, 4000);
  REQUIRE(c.ranges() == 2);
  CHECK(c.first_chunk(0) == 0);
  CHECK(c.begin(c.first_chunk(1)) == 3000);  // a chunk boundary at the range boundary
  CHECK(c.first_chunk(2) == c.count());
  for (int r = 0; r < 2; ++r) {
    const std::size_t f = c.first_chunk(r), l = c.first_chunk(r + 1);
    const std::size_t len = bounds[static_cast<std::size_t>(r) + 1] - bounds[static_cast<std::size_t>(r)];
    CHECK(c.end(f) - c.begin(f) == len / RangeChunks::kShrink);  // 1/8 of the range first
    for (std::size_t k = f; k + 1 < l; ++k) {
      CHECK(c.end(k) - c.begin(k) >= c.end(k + 1) - c.begin(k + 1));  // never growing
      CHECK(c.end(k) - c.begin(k) >= RangeChunks::kMinChunk);
    }
    CHECK(c.end(l - 1) - c.begin(l - 1) <= RangeChunks::kMinChunk);  // small at the back
  }
}

TEST_CASE("range chunks: the owner takes its range from the front and a thief from the back") {
  const std::array<std::uint32_t, 3> bounds{0, 1000, 2000};
  RangeChunks c;
  c.reset(bounds, 2000, 2);
  const std::size_t r1 = c.first_chunk(1);
  std::size_t k = 0;
  // thread 1 alone: its own range in index order, then range 0 from its last chunk down
  std::vector<std::size_t> order;
  while (c.next(1, k)) order.push_back(k);
  REQUIRE(order.size() == c.count());
  for (std::size_t q = 0; q < c.count() - r1; ++q) CHECK(order[q] == r1 + q);
  for (std::size_t q = c.count() - r1; q < order.size(); ++q) CHECK(order[q] == c.count() - 1 - q);
  // rearmed: interleaved, thread 0 front of range 0, thread 1 front of range 1
  c.rearm();
  REQUIRE(c.next(0, k));
  CHECK(k == 0);
  REQUIRE(c.next(1, k));
  CHECK(k == r1);
  // a thread beyond the ranges (a larger team) only steals
  REQUIRE(c.next(5, k));
  CHECK(k == r1 - 1);
}

TEST_CASE("range chunks: stale or unsorted or missing bounds give equal ranges and one range one chunk") {
  RangeChunks c;
  const std::array<std::uint32_t, 3> stale{0, 500, 900};  // from 900 particles, now 1200
  c.reset(stale, 1200, 2);
  check_cover(c, 1200);
  CHECK(c.begin(c.first_chunk(1)) == 600);
  c.reset({}, 1200, 3);
  check_cover(c, 1200);
  CHECK(c.begin(c.first_chunk(2)) == 800);
  const std::array<std::uint32_t, 4> unsorted{0, 900, 500, 1200};
  c.reset(unsorted, 1200, 3);
  check_cover(c, 1200);
  CHECK(c.begin(c.first_chunk(1)) == 400);
  c.reset({}, 1200, 1);
  CHECK(c.count() == 1);
  check_cover(c, 1200);
  const std::array<std::uint32_t, 3> one_empty{0, 0, 700};  // an empty range has no chunk
  c.reset(one_empty, 700, 2);
  check_cover(c, 700);
  CHECK(c.first_chunk(0) == c.first_chunk(1));
  std::size_t k = 0;
  REQUIRE(c.next(0, k));  // its thread steals at once
  CHECK(k == c.count() - 1);
}

TEST_CASE("range chunks: four threads racing take every chunk exactly once") {
  std::vector<std::uint32_t> bounds{0, 2500, 2600, 7000, 9000};
  RangeChunks c;
  for (int round = 0; round < 50; ++round) {
    c.reset(bounds, 9000, 4);
    std::vector<int> taken(c.count(), 0);
#pragma omp parallel num_threads(4)
    {
      std::vector<std::size_t> mine;
      for (std::size_t k = 0; c.next(omp_get_thread_num(), k);) mine.push_back(k);
#pragma omp critical
      for (const std::size_t k : mine) ++taken[k];
    }
    CHECK(std::count(taken.begin(), taken.end(), 1) == static_cast<std::ptrdiff_t>(c.count()));
    bounds[2] = static_cast<std::uint32_t>(2600 + 50 * round);  // a moving boundary
  }
}

TEST_CASE("list build: the same lists and history on 1 to 3 threads and any ranges") {
  // a settled cloud's particles; pair and wall lists built from one old list on different
  // thread counts and ranges (equal, lopsided, empty, stale, unsorted) must agree entry by
  // entry, with and without a renumbering, with bonded entries carried beyond reach and law
  // slots
  const ContactParams p{1200.0, 200.0, 0.3, 0.1, 0.4};
  WorldConfig cfg = dem_test::quiet_config(5e-5, Vec3(-0.03, -0.03, -0.01), Vec3(0.03, 0.03, 0.1));
  cfg.gravity = Vec3(0, 0, -9.81);
  World w(cfg, p, p);
  const PackingSpec spec = dem_test::box_packing(1500, 1.0e-3, 2.0e-3, 5, 0.02, 0.06);
  for (const auto& s : random_loose_packing(spec)) w.add_particle(s.x, s.radius, dem_test::rho_s1);
  dem_test::add_box_walls(w, 0.02);
  w.initialize();
  w.advance(3000);
  const Particles& P = w.particles();
  PairList old = w.pair_list();  // history: touching pairs with ξ != 0
  REQUIRE(old.entries() > 1000);
  // bonded entries (carried when beyond reach) and law slots: the special-entry paths
  for (std::size_t k = 0; k < old.entries(); k += 3) old.state[k] = PairState::bonded;
  for (std::size_t k = 1; k < old.entries(); k += 7) old.law_slot[k] = 2;
  old.special = 1;
  const WallContactList& wall_old = w.wall_list();
  std::vector<WallSetState> sets;
  for (std::size_t k = 0; k < 5; ++k) sets.push_back(w.wall_state(k));
  const double skin = 0.4e-3;
  CellGrid grid;
  grid.configure(*cfg.domain_min, *cfg.domain_max, 2 * spec.r_max + skin, 1u << 20);
  grid.bin(P.x);
  const auto n = static_cast<std::uint32_t>(P.size());
  std::vector<std::uint32_t> shuffled(n);  // a renumbering: new index -> old index
  for (std::uint32_t k = 0; k < n; ++k) shuffled[k] = (k * 7919u) % n;  // 7919 prime, n = 1500
  std::size_t compared_history = 0, compared_lost = 0;
  for (const bool renumbered : {false, true}) {
    CAPTURE(renumbered);
    const std::span<const std::uint32_t> old_index =
        renumbered ? std::span<const std::uint32_t>(shuffled) : std::span<const std::uint32_t>();
    struct Built {
      PairList pairs;
      WallContactList walls;
      std::vector<LostPair> lost;
    };
    auto build = [&](int threads, const std::vector<std::uint32_t>& ranges) {
      Built b;
      BuildScratch scratch;
      build_pair_list(P, grid, skin, old, old_index, b.pairs, threads, ranges, scratch, b.lost);
      build_wall_list(P, w.wall_elements(), sets, skin, wall_old, old_index, b.walls, threads, ranges,
                      scratch);
      return b;
    };
    auto same_xi = [](const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
      bool same = a.size() == b.size();
      for (std::size_t k = 0; same && k < a.size(); ++k) same = a[k] == b[k];
      return same;
    };
    const Built ref = build(1, {});
    REQUIRE(ref.pairs.entries() > old.entries() / 2);
    REQUIRE(ref.walls.entries() > 50);
    const std::vector<std::vector<std::uint32_t>> cuts{
        {}, {0, n / 2, n}, {0, 40, n}, {0, n - 40, n}, {0, 100, 1000, n}, {0, 0, n / 3, n},
        {0, n, n, n}, {0, 7, 9}, {0, 900, 600, n}};
    for (const auto& cut : cuts)
      for (int threads = 2; threads <= 3; ++threads) {
        CAPTURE(threads, cut);
        const Built got = build(threads, cut);
        CHECK(got.pairs.offset == ref.pairs.offset);
        CHECK(got.pairs.j == ref.pairs.j);
        CHECK(got.pairs.state == ref.pairs.state);
        CHECK(got.pairs.law_slot == ref.pairs.law_slot);
        CHECK(got.pairs.touching == ref.pairs.touching);
        CHECK(got.pairs.sqrt_m_eff == ref.pairs.sqrt_m_eff);
        CHECK(got.pairs.special == ref.pairs.special);
        CHECK(got.pairs.max_per_particle == ref.pairs.max_per_particle);
        CHECK(same_xi(got.pairs.xi, ref.pairs.xi));
        CHECK(got.lost.size() == ref.lost.size());
        CHECK(got.walls.offset == ref.walls.offset);
        CHECK(got.walls.element == ref.walls.element);
        CHECK(got.walls.touching == ref.walls.touching);
        CHECK(same_xi(got.walls.xi, ref.walls.xi));
      }
    for (std::size_t k = 0; k < ref.pairs.xi.size(); ++k) compared_history += ref.pairs.xi[k].squaredNorm() > 0.0;
    compared_lost += ref.lost.size();
    CHECK(ref.pairs.special > 100);  // states and slots were carried, not only defaults
  }
  CHECK(compared_history > 100);  // the carried history was compared, not only zeros
  CHECK(compared_lost > 0);       // and pairs that fell out of the list were reported
}
