// Contact search: the Verlet list finds exactly the pairs a brute-force search finds, and the
// per-contact history survives rebuilds and renumbering.
#include "dem_test_support.hpp"

#include <map>
#include <set>

#include "dem/packing.hpp"
#include "dem/rng.hpp"
#include "dem/walls.hpp"

using namespace thixodem::dem;
using namespace dem_test;

namespace {
// 400 spheres poured into a 40 mm box: dense, persistent contacts after ~0.1 s.
World cloud(int threads, std::uint64_t reorder_every) {
  const ContactParams p{1200.0, 200.0, 0.3, 0.1, 0.4};
  WorldConfig c = quiet_config(5e-5, Vec3(-0.03, -0.03, -0.01), Vec3(0.03, 0.03, 0.1), threads);
  c.gravity = Vec3(0, 0, -9.81);
  c.reorder_interval_steps = reorder_every;
  World w(c, p, p);
  Rng rng(99);
  for (const auto& s : random_loose_packing(box_packing(400, 1.5e-3, 3.0e-3, 17, 0.02, 0.06)))
    w.add_particle(s.x, s.radius, rho_s1, Vec3(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), 0));
  add_box_walls(w, 0.02);
  return w;
}
}  // namespace

TEST_CASE("Verlet list holds every pair within reach (brute-force check)") {
  World w = cloud(1, 1000);
  w.initialize();
  w.advance(2500);
  const auto& P = w.particles();
  const auto& L = w.pair_list();
  std::set<std::pair<std::uint32_t, std::uint32_t>> listed;
  for (std::size_t i = 0; i + 1 < L.offset.size(); ++i)
    for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k) {
      const auto a = static_cast<std::uint32_t>(std::min<std::size_t>(i, L.j[k]));
      const auto b = static_cast<std::uint32_t>(std::max<std::size_t>(i, L.j[k]));
      CHECK(listed.insert({a, b}).second);  // each pair once
    }
  std::size_t touching = 0;
  for (std::uint32_t i = 0; i < P.size(); ++i)
    for (std::uint32_t j = i + 1; j < P.size(); ++j)
      if ((P.x[i] - P.x[j]).norm() < P.radius[i] + P.radius[j]) {
        ++touching;
        CHECK(listed.count({i, j}) == 1);
      }
  CHECK(touching > 100);  // the test means something
  CHECK(w.contact_stats().particle_particle == touching);
  CHECK(w.rebuild_count() > 3);
}

TEST_CASE("per-contact history survives rebuilds and renumbering (same run either way)") {
  // Renumbering at every rebuild vs never must give the same physics: only the summation order
  // differs. ξ is re-oriented when a pair's owner changes.
  World a = cloud(1, 1);
  World b = cloud(1, 1000000);
  a.initialize();
  b.initialize();
  a.advance(1500);
  b.advance(1500);
  REQUIRE(a.reorder_count() > 3);
  REQUIRE(b.reorder_count() == 1);  // the initial one
  double max_dx = 0.0;
  for (std::uint32_t id = 0; id < a.particles().size(); ++id)
    max_dx = std::max(max_dx, (a.particles().x[a.index_of(id)] - b.particles().x[b.index_of(id)]).norm());
  CHECK(max_dx < 1e-12);
  // and the tangential springs of touching pairs agree pair by pair
  auto springs = [](const World& w) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, Vec3> m;
    for (const auto& c : w.contacts()) {
      Vec3 s = c.spring_tangential;  // on j; flip to "larger id relative to smaller id"
      if (c.id_i > c.id_j) s = -s;
      m[{std::min(c.id_i, c.id_j), std::max(c.id_i, c.id_j)}] = s;
    }
    return m;
  };
  const auto sa = springs(a), sb = springs(b);
  REQUIRE(sa.size() == sb.size());
  double max_ds = 0.0, max_s = 0.0;
  for (const auto& [k, v] : sa) {
    max_ds = std::max(max_ds, (v - sb.at(k)).norm());
    max_s = std::max(max_s, v.norm());
  }
  REQUIRE(max_s > 0.0);
  CHECK(max_ds < 1e-9 * max_s);
}

TEST_CASE("pair states: set, query, carried across rebuilds, and same-clump pairs leave the list") {
  World w = cloud(1, 1);
  w.initialize();
  w.advance(1500);
  const auto contacts = w.contacts();
  REQUIRE(contacts.size() > 10);
  const ContactInfo c = contacts[contacts.size() / 2];
  const std::uint32_t ida = c.id_i, idb = c.id_j;
  CHECK(w.set_pair_state(c.i, c.j, PairState::bonded, 42));
  CHECK(w.pair_state(c.j, c.i) == PairState::bonded);
  w.request_rebuild();
  w.advance(50);  // rebuilds (and renumbers: interval 1)
  const std::size_t a = w.index_of(ida), b = w.index_of(idb);
  CHECK(w.pair_state(a, b) == PairState::bonded);
  CHECK(w.pair_law_slot(a, b) == 42);
  // clump them: their pair is dropped at the next rebuild
  w.set_clump(a, 0);
  w.set_clump(b, 0);
  w.advance(1);
  CHECK(w.pair_law_slot(w.index_of(ida), w.index_of(idb)) == -1);
  bool listed = false;
  const std::size_t na = w.index_of(ida), nb = w.index_of(idb);
  const auto& L = w.pair_list();
  for (std::size_t i : {na, nb})
    for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k) listed |= (L.j[k] == na || L.j[k] == nb);
  CHECK_FALSE(listed);
}

TEST_CASE("random loose packing: seeded, reproducible, no overlaps, inside the region") {
  PackingSpec spec;
  spec.count = 2000;
  spec.r_min = 1.5e-3;
  spec.r_max = 3.0e-3;
  spec.seed = 123;
  spec.region.shape = PackingRegion::Shape::annulus;
  spec.region.rho_min = 0.0132;
  spec.region.rho_max = 0.05;
  spec.region.z_min = 0.0;
  spec.region.z_max = 0.06;
  const auto a = random_loose_packing(spec), b = random_loose_packing(spec);
  REQUIRE(a.size() == 2000);
  for (std::size_t k = 0; k < a.size(); ++k) {
    REQUIRE(a[k].x == b[k].x);
    REQUIRE(a[k].radius == b[k].radius);
    const double rho = std::hypot(a[k].x.x(), a[k].x.y());
    CHECK(rho >= 0.0132 + a[k].radius);
    CHECK(rho <= 0.05 - a[k].radius);
    CHECK(a[k].x.z() >= a[k].radius);
    CHECK(a[k].x.z() <= 0.06 - a[k].radius);
    CHECK(a[k].radius >= 1.5e-3);
    CHECK(a[k].radius <= 3.0e-3);
  }
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j)
      REQUIRE((a[i].x - a[j].x).norm() >= a[i].radius + a[j].radius);
  spec.seed = 124;
  CHECK(random_loose_packing(spec)[0].x != a[0].x);
  // an impossible fill is refused with the fraction reached
  spec.count = 20000;
  CHECK_THROWS_WITH(random_loose_packing(spec), Catch::Contains("solid fraction reached"));
}

namespace {
// How spread out through range r its edge particles are (those with a listed partner in
// another range): the index span they occupy at the range's ends, over their count (1: packed
// at the ends; about 1 / (their share of the range) when spread through it).
struct EdgeSpread {
  std::size_t edge = 0, span = 0, size = 0;
};
EdgeSpread edge_spread(const World& w, int r) {
  const auto ranges = w.pass_ranges();
  const std::uint32_t lo = ranges[r], hi = ranges[r + 1];
  const auto& L = w.pair_list();
  auto range_of = [&](std::uint32_t i) {
    int q = 0;
    while (i >= ranges[q + 1]) ++q;
    return q;
  };
  std::vector<std::uint8_t> lower(hi - lo, 0), upper(hi - lo, 0);
  for (std::uint32_t i = 0; i + 1 < L.offset.size(); ++i)
    for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k) {
      const std::uint32_t j = L.j[k];
      const int ri = range_of(i), rj = range_of(j);
      if (ri == rj) continue;
      for (const auto& [a, ra, rb] : {std::tuple{i, ri, rj}, std::tuple{j, rj, ri}})
        if (ra == r) (rb < r ? lower : upper)[a - lo] = 1;
    }
  EdgeSpread s;
  s.size = hi - lo;
  // the lower edge runs from lo to its last particle, the upper one from its first to hi
  std::size_t last_lower = 0, first_upper = s.size;
  for (std::size_t k = 0; k < s.size; ++k) {
    if (lower[k]) {
      ++s.edge;
      last_lower = k + 1;
    } else if (upper[k]) {
      ++s.edge;
      first_upper = std::min(first_upper, k);
    }
  }
  s.span = last_lower + (s.size - first_upper);
  return s;
}
}  // namespace

TEST_CASE("two threads: the particles on a range's edge are numbered at its ends") {
  // The renumbering groups each range's particles with partners in another range at the
  // range's ends (their state is read by the other core every step: whole cache lines of them
  // cross instead of one particle per line). Measured right after a renumbering (one at every
  // rebuild): the edge particles fill the ends of each range; in plain Morton order they are
  // spread through it (here over 2.4x and 3.5x their count).
  // Three threads: the middle range has edges on both sides (a particle next to both goes
  // with the lower one); most of its particles are edge particles, so no interior check there.
  for (const int threads : {2, 3}) {
    World w = cloud(threads, 1);
    w.initialize();
    w.advance(1500);
    REQUIRE(w.reorder_count() > 3);
    REQUIRE(w.pass_ranges().size() == static_cast<std::size_t>(threads) + 1);
    for (int r = 0; r < threads; ++r) {
      const EdgeSpread s = edge_spread(w, r);
      INFO(threads << " threads, range " << r << ": " << s.edge << " edge particles of " << s.size
                   << " over " << s.span);
      REQUIRE(s.edge > 10);                                    // a real boundary
      if (r == 0 || r == threads - 1) CHECK(s.edge < s.size / 2);  // and a real interior
      CHECK(s.span < 2 * s.edge);  // packed at the ends (a list rebuilt since may add a few)
    }
  }
}
