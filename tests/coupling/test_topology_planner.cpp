#include <catch2/catch.hpp>
#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include "coupling/topology_planner.hpp"

using namespace thixodem;
using coupling::TopologyView;
using dem::ParticleClass;
using kinetics::DiscreteCounts;

namespace {
// An n×n×n simple cubic lattice of touching spheres: each touches its 6 lattice neighbours.
// Ids are 100 + 3k (ids need not be dense), local shear = the particle's height (so "highest
// shear" is the top layer), everything dispersed and free.
TopologyView lattice(int n) {
  TopologyView v;
  auto at = [n](int x, int y, int z) { return static_cast<std::uint32_t>((z * n + y) * n + x); };
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        v.id.push_back(100 + 3 * at(x, y, z));
        v.clump.push_back(-1);
        v.local_shear.push_back(z);
        if (x + 1 < n) v.pairs.push_back({at(x, y, z), at(x + 1, y, z), false, true});
        if (y + 1 < n) v.pairs.push_back({at(x, y, z), at(x, y + 1, z), false, true});
        if (z + 1 < n) v.pairs.push_back({at(x, y, z), at(x, y, z + 1), false, true});
      }
  return v;
}

// Applies a plan to the view the way the engine would (delete, merge, create), by ids.
void apply(TopologyView& v, const coupling::TopologyPlan& plan) {
  std::map<std::uint32_t, std::uint32_t> k_of;
  for (std::uint32_t k = 0; k < v.size(); ++k) k_of[v.id[k]] = k;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> e_of;
  for (std::size_t e = 0; e < v.pairs.size(); ++e)
    e_of[std::minmax(v.pairs[e].a, v.pairs[e].b)] = e;
  auto pair_of = [&](const dem::IdPair& p) -> TopologyView::Pair& {
    return v.pairs.at(e_of.at(std::minmax(k_of.at(p.id_i), k_of.at(p.id_j))));
  };
  for (const auto& p : plan.delete_bonds) {
    REQUIRE(pair_of(p).bonded);
    pair_of(p).bonded = false;
  }
  std::int32_t next = 0;
  for (std::int32_t c : v.clump) next = std::max(next, c + 1);
  for (const auto& ids : plan.merges) {  // whole clumps of any member join
    std::set<std::int32_t> old;
    for (std::uint32_t id : ids)
      if (v.clump[k_of.at(id)] >= 0) old.insert(v.clump[k_of.at(id)]);
    for (std::uint32_t k = 0; k < v.size(); ++k)
      if (old.count(v.clump[k])) v.clump[k] = next;
    for (std::uint32_t id : ids) v.clump[k_of.at(id)] = next;
    ++next;
  }
  for (auto& p : v.pairs)  // bonds inside one clump end
    if (p.bonded && v.clump[p.a] >= 0 && v.clump[p.a] == v.clump[p.b]) p.bonded = false;
  for (const auto& p : plan.create_bonds) {
    REQUIRE_FALSE(pair_of(p).bonded);
    REQUIRE(pair_of(p).touching);
    pair_of(p).bonded = true;
  }
}

DiscreteCounts counts(const TopologyView& v) { return coupling::count_classes(coupling::classes_of(v)); }

void check_rule_0(const TopologyView& v) {  // touching bondable pairs are bonded
  const auto cls = coupling::classes_of(v);
  for (const auto& p : v.pairs) {
    if (!p.touching || (v.clump[p.a] >= 0 && v.clump[p.a] == v.clump[p.b])) continue;
    if (cls[p.a] != ParticleClass::dispersed && cls[p.b] != ParticleClass::dispersed) CHECK(p.bonded);
  }
}
}  // namespace

TEST_CASE("topology plan: from a dispersed bed to the rest target in one plan (counts exact, every flocculated pair bonded)") {
  TopologyView v = lattice(8);  // 512 particles
  const DiscreteCounts target{0, 480, 32};
  const auto plan = coupling::plan_topology(v, target, 7);
  CHECK(plan.before.dispersed == 512);
  CHECK(plan.delete_bonds.empty());
  apply(v, plan);
  const DiscreteCounts got = counts(v);
  CHECK(got.clumped == 0);
  CHECK(got.flocculated == 480);
  CHECK(got.dispersed == 32);
  CHECK(plan.achieved.flocculated == 480);
  CHECK(plan.unmet_flocculated == 0);
  check_rule_0(v);
  // where it is calm first: the dispersed ones left are the highest (local shear = height)
  const auto cls = coupling::classes_of(v);
  for (std::uint32_t k = 0; k < v.size(); ++k)
    if (cls[k] == ParticleClass::dispersed) CHECK(v.local_shear[k] >= 6.0);
}

TEST_CASE("topology plan: dispersal takes the most sheared flocculated particles first and meets the count") {
  TopologyView v = lattice(8);
  apply(v, coupling::plan_topology(v, {0, 512, 0}, 1));
  REQUIRE(counts(v).flocculated == 512);
  const auto plan = coupling::plan_topology(v, {0, 448, 64}, 1);  // the top layer must go
  CHECK(plan.create_bonds.empty());
  apply(v, plan);
  CHECK(counts(v).flocculated == 448);
  const auto cls = coupling::classes_of(v);
  for (std::uint32_t k = 0; k < v.size(); ++k)
    if (cls[k] == ParticleClass::dispersed) CHECK(v.local_shear[k] == 7.0);
  check_rule_0(v);
}

TEST_CASE("topology plan: a bond broken by stress is not counted twice (the plan starts from the DEM's classes)") {
  TopologyView v = lattice(6);
  apply(v, coupling::plan_topology(v, {0, 216, 0}, 3));
  // the DEM breaks every bond of one corner particle by stress: it is dispersed now
  std::uint32_t corner = 0;
  for (auto& p : v.pairs)
    if (p.a == corner || p.b == corner) p.bonded = false;
  REQUIRE(counts(v).dispersed == 1);
  SECTION("the kinetics dispersed one particle in the same macro step: nothing more to do") {
    const auto plan = coupling::plan_topology(v, {0, 215, 1}, 3);
    CHECK(plan.delete_bonds.empty());
    CHECK(plan.create_bonds.empty());
    CHECK(plan.achieved.dispersed == 1);
  }
  SECTION("the kinetics dispersed none: the count is restored, no bond deleted") {
    const auto plan = coupling::plan_topology(v, {0, 216, 0}, 3);
    CHECK(plan.delete_bonds.empty());
    CHECK(plan.flocculated_by_rule == 1);
    apply(v, plan);
    CHECK(counts(v).flocculated == 216);
  }
}

TEST_CASE("topology plan: touching flocculated particles that are not bonded get a bond (new contacts)") {
  TopologyView v = lattice(4);
  apply(v, coupling::plan_topology(v, {0, 64, 0}, 2));
  // a new contact between two flocculated particles: add a (touching) diagonal pair
  v.pairs.push_back({0, 5, false, true});
  const auto plan = coupling::plan_topology(v, {0, 64, 0}, 2);
  REQUIRE(plan.create_bonds.size() == 1);
  CHECK(std::minmax(plan.create_bonds[0].id_i, plan.create_bonds[0].id_j) ==
        std::minmax(v.id[0], v.id[5]));
  CHECK(plan.bonds_for_new_contacts == 1);
}

TEST_CASE("topology plan: clumps grow from flocs first, merge touching components, never split") {
  TopologyView v = lattice(6);
  apply(v, coupling::plan_topology(v, {0, 200, 16}, 5));
  const auto plan = coupling::plan_topology(v, {20, 180, 16}, 5);
  CHECK(plan.new_clumped == 20);
  // drawn from the flocculated particles: the dispersed count is untouched
  apply(v, plan);
  DiscreteCounts got = counts(v);
  CHECK(got.clumped == 20);
  CHECK(got.dispersed == 16);
  CHECK(got.flocculated == 180);
  // every clump is a touching component: two members of different clumps never touch
  for (const auto& p : v.pairs)
    if (v.clump[p.a] >= 0 && v.clump[p.b] >= 0) CHECK(v.clump[p.a] == v.clump[p.b]);
  check_rule_0(v);
  SECTION("a smaller clumped target keeps every clump and reports the excess") {
    const auto shrink = coupling::plan_topology(v, {5, 195, 16}, 5);
    CHECK(shrink.merges.empty());
    CHECK(shrink.clumped_excess == 15);
    CHECK(shrink.achieved.clumped == 20);
  }
  SECTION("a new clumped particle next to an existing clump joins it whole") {
    const auto grow = coupling::plan_topology(v, {40, 160, 16}, 5);
    apply(v, grow);
    CHECK(counts(v).clumped == 40);
    for (const auto& p : v.pairs)
      if (v.clump[p.a] >= 0 && v.clump[p.b] >= 0) CHECK(v.clump[p.a] == v.clump[p.b]);
  }
}

TEST_CASE("topology plan: the plan does not depend on the order of the particles in the view") {
  TopologyView a = lattice(5);
  TopologyView b;  // the same particles listed backwards
  const std::uint32_t n = static_cast<std::uint32_t>(a.size());
  for (std::uint32_t k = 0; k < n; ++k) {
    b.id.push_back(a.id[n - 1 - k]);
    b.clump.push_back(a.clump[n - 1 - k]);
    b.local_shear.push_back(a.local_shear[n - 1 - k]);
  }
  for (auto p : a.pairs) b.pairs.push_back({n - 1 - p.b, n - 1 - p.a, p.bonded, p.touching});
  const DiscreteCounts target{6, 100, 19};
  auto sorted = [](std::vector<dem::IdPair> v) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> s;
    for (auto p : v) s.push_back(std::minmax(p.id_i, p.id_j));
    std::sort(s.begin(), s.end());
    return s;
  };
  const auto pa = coupling::plan_topology(a, target, 11), pb = coupling::plan_topology(b, target, 11);
  CHECK(sorted(pa.create_bonds) == sorted(pb.create_bonds));
  auto merged = [](std::vector<std::vector<std::uint32_t>> m) {
    std::sort(m.begin(), m.end());
    return m;
  };
  CHECK(merged(pa.merges) == merged(pb.merges));
}

TEST_CASE("topology plan: targets that do not sum to the particles, and pairs out of range, are refused") {
  TopologyView v = lattice(3);
  CHECK_THROWS_AS(coupling::plan_topology(v, {0, 10, 10}, 1), std::invalid_argument);
  CHECK_THROWS_AS(coupling::plan_topology(v, {0, -1, 28}, 1), std::invalid_argument);
  v.pairs.push_back({0, 99, false, true});
  CHECK_THROWS_AS(coupling::plan_topology(v, {0, 0, 27}, 1), std::invalid_argument);
}
