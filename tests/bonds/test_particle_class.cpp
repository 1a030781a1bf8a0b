// The particle class has one writer, the world, which derives it from the topology (in a clump
// → clumped; holding a bond → flocculated; else dispersed): a bond made, a bond broken by its
// strength, a bond deleted, a merge into a clump. A break by strength changes the class once
// and is reported once (BondNetwork::stress_breaks), so a coupling that plans from the current
// classes never counts it twice.
#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include "bond_test_support.hpp"
#include "dem/world_checkpoint.hpp"
#include "engine_test_support.hpp"

using namespace thixodem::dem;
using engine_test::bench_contact;
using engine_test::KinematicDriver;
using engine_test::quiet_config;

namespace {

constexpr double r = 1.5e-3, gap = 1e-8;  // m: a chain of nearly touching spheres

// `count` spheres along the oblique normal, added in reverse order so that persistent ids and
// the chain order differ; chain position k has id count − 1 − k.
void add_chain(World& w, int count) {
  const Vec3 n = bond_test::oblique_normal();
  for (int k = count - 1; k >= 0; --k) w.add_particle(Vec3::Constant(0.01) + k * (2.0 * r + gap) * n, r, 2897.0);
}

ParticleClass cls(const World& w, std::uint32_t id) { return w.class_of_id(id); }

// The rule, computed here from the pair list and the clump indices.
void check_class_rule(const World& w) {
  const Particles& p = w.particles();
  const PairList& l = w.pair_list();
  std::vector<int> bonded(p.size(), 0);
  for (std::size_t i = 0; i + 1 < l.offset.size(); ++i)
    for (std::uint32_t e = l.offset[i]; e < l.offset[i + 1]; ++e)
      if (l.state[e] == PairState::bonded) {
        ++bonded[i];
        ++bonded[l.j[e]];
      }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const ParticleClass expected = p.clump[i] >= 0 ? ParticleClass::clumped
                                   : bonded[i] > 0 ? ParticleClass::flocculated
                                                   : ParticleClass::dispersed;
    REQUIRE(p.class_id[i] == static_cast<std::uint8_t>(expected));
  }
}

}  // namespace

TEST_CASE("particle class: a bond made, then broken by its strength, changes the classes once and the break is reported once") {
  // chain ids A = 2, B = 1, C = 0 (positions 0, 1, 2); bonds A–B and B–C; C pulled away slowly
  const std::uint32_t A = 2, B = 1, C = 0;
  const BondLaw law = bond_test::series1_law();
  WorldConfig cfg = quiet_config(1e-5);
  World w(cfg, bench_contact(), bench_contact());
  add_chain(w, 3);
  BondNetwork net(law);
  KinematicDriver drive;
  w.set_bonded_law(&net);
  w.add_extension(&drive);
  w.initialize();
  for (const std::uint32_t id : {A, B, C}) CHECK(cls(w, id) == ParticleClass::dispersed);
  const std::vector<IdPair> pairs{{A, B}, {B, C}};
  REQUIRE(net.create_bonds(w, pairs).created == 2);
  for (const std::uint32_t id : {A, B, C}) CHECK(cls(w, id) == ParticleClass::flocculated);
  CHECK(w.pair_state_of_ids(A, B) == PairState::bonded);
  CHECK(w.pair_state_of_ids(C, B) == PairState::bonded);
  CHECK(w.pair_state_of_ids(A, C) == PairState::dispersed);  // not a pair of the chain
  CHECK(net.stress_breaks().bonds == 0);
  check_class_rule(w);

  const BondGeometry g = bond_geometry(r, r, law.radius_coefficient);
  const double s_c = law.sigma_c * g.area / law.k_n;  // stretch at σ = σ_c in pure tension
  const double v0 = s_c / 1000.0 / w.dt_s();
  drive.drive(w, A, Vec3::Zero());
  drive.drive(w, B, Vec3::Zero());
  drive.drive(w, C, v0 * bond_test::oblique_normal());
  int changes_C = 0, changes_AB = 0;
  ParticleClass last_C = cls(w, C);
  std::uint64_t broken_at = 0;
  for (std::uint64_t k = 1; k <= 1500; ++k) {
    if (k % 100 == 0) w.request_rebuild();  // the classes are derived again at each rebuild
    w.step();
    check_class_rule(w);
    if (cls(w, C) != last_C) {
      ++changes_C;
      last_C = cls(w, C);
    }
    changes_AB += cls(w, A) != ParticleClass::flocculated || cls(w, B) != ParticleClass::flocculated;
    if (net.size() == 1 && broken_at == 0) broken_at = k;
  }
  REQUIRE(broken_at > 900);  // by σ_c, near a stretch of s_c (1000 steps)
  CHECK(w.rebuild_count() > 10);
  CHECK(changes_C == 1);  // flocculated → dispersed, once
  CHECK(cls(w, C) == ParticleClass::dispersed);
  CHECK(changes_AB == 0);  // B still holds its bond to A
  CHECK(w.pair_state_of_ids(B, C) == PairState::dispersed);
  REQUIRE(net.break_log().size() == 1);
  CHECK(net.break_log()[0].cause == BondEnd::tensile);
  // reported once: one bond, one dispersal (C; B is still bonded)
  CHECK(net.stress_breaks().bonds == 1);
  CHECK(net.stress_breaks().dispersed_ids == std::vector<std::uint32_t>{C});
  const StressBreaks taken = net.take_stress_breaks();
  CHECK(taken.bonds == 1);
  CHECK(taken.dispersed_ids == std::vector<std::uint32_t>{C});
  CHECK(net.stress_breaks().bonds == 0);
  CHECK(net.stress_breaks().dispersed_ids.empty());
  w.advance(200);
  CHECK(net.stress_breaks().bonds == 0);  // nothing is reported again
  CHECK(cls(w, C) == ParticleClass::dispersed);

  // a deletion (the coupling's own operation) changes the classes but is no stress break
  const std::vector<IdPair> ab{{B, A}};
  REQUIRE(net.delete_bonds(w, ab).deleted == 1);
  CHECK(cls(w, A) == ParticleClass::dispersed);
  CHECK(cls(w, B) == ParticleClass::dispersed);
  CHECK(net.stress_breaks().bonds == 0);
  check_class_rule(w);
}

TEST_CASE("particle class: a merge makes its members clumped, bonds to the outside keep their partners flocculated") {
  // chain ids (positions 0..3): A = 3, B = 2, C = 1, D = 0; bonds A–B, B–C, C–D; merge {B, C}
  const std::uint32_t A = 3, B = 2, C = 1, D = 0;
  World w(quiet_config(1e-5), bench_contact(), bench_contact());
  add_chain(w, 4);
  BondNetwork net(bond_test::series1_law());
  ClumpSystem clumps;
  w.set_bonded_law(&net);
  w.add_extension(&clumps);
  w.initialize();
  const std::vector<IdPair> pairs{{A, B}, {B, C}, {C, D}};
  REQUIRE(net.create_bonds(w, pairs).created == 3);
  const std::vector<std::uint32_t> bc{B, C};
  const std::int32_t c = clumps.merge(w, bc);
  CHECK(w.clump_of_id(B) == c);
  CHECK(w.clump_of_id(C) == c);
  CHECK(w.clump_of_id(A) == -1);
  CHECK(cls(w, B) == ParticleClass::clumped);  // clumped wins over bonded
  CHECK(cls(w, C) == ParticleClass::clumped);
  CHECK(cls(w, A) == ParticleClass::flocculated);
  CHECK(cls(w, D) == ParticleClass::flocculated);
  CHECK(w.pair_state_of_ids(B, C) == PairState::same_clump);
  check_class_rule(w);
  w.step();  // the rebuild the merge asked for ends the bond inside the clump
  check_class_rule(w);
  REQUIRE(net.break_log().size() == 1);
  CHECK(net.break_log()[0].cause == BondEnd::absorbed_into_clump);
  CHECK(net.stress_breaks().bonds == 0);  // an absorption is no break by strength
  CHECK(net.size() == 2);
  // the members' bond to the outside can end: the member stays clumped, the partner disperses
  const std::vector<IdPair> ab{{A, B}};
  REQUIRE(net.delete_bonds(w, ab).deleted == 1);
  CHECK(cls(w, A) == ParticleClass::dispersed);
  CHECK(cls(w, B) == ParticleClass::clumped);
  CHECK(cls(w, D) == ParticleClass::flocculated);
  // and a clump absorbs a flocculated particle: clumped, its bond to the member ends
  const std::vector<std::uint32_t> cd{D, C};
  CHECK(clumps.merge(w, cd) == c);  // merged into the existing clump: its index is kept
  CHECK(cls(w, D) == ParticleClass::clumped);
  w.step();
  check_class_rule(w);
  CHECK(net.size() == 0);
  CHECK(net.stress_breaks().bonds == 0);
}

TEST_CASE("particle class: a restored world derives the classes of its restored topology") {
  World a(engine_test::pile_config(1), bench_contact(), bench_contact());
  engine_test::add_lattice_block(a, 4, 4, 2, 1e-3, 3);
  BondNetwork net(bond_test::series1_law());
  ClumpSystem clumps;
  a.set_bonded_law(&net);
  a.add_extension(&clumps);
  a.initialize();
  std::vector<IdPair> pairs;
  for (const ContactInfo& ci : a.contacts())
    if (ci.overlap > 0.0 && ci.id_i % 3 != 0 && ci.id_j % 3 != 0) pairs.push_back({ci.id_i, ci.id_j});
  REQUIRE(net.create_bonds(a, pairs).created > 5);
  const std::vector<std::uint32_t> members{0, 1};
  clumps.merge(a, members);
  a.advance(30);
  check_class_rule(a);
  const WorldCheckpoint wc = a.checkpoint();
  const BondNetworkCheckpoint bc = net.checkpoint(a);
  const ClumpSystemCheckpoint cc = clumps.checkpoint();

  World b(engine_test::pile_config(1), bench_contact(), bench_contact());
  engine_test::add_lattice_block(b, 4, 4, 2, 1e-3, 3);
  BondNetwork net_b(BondLaw{1.0, 1.0, 1.0, 1.0, 1.0});
  ClumpSystem clumps_b;
  b.set_bonded_law(&net_b);
  b.add_extension(&clumps_b);
  b.initialize();
  WorldCheckpoint damaged = wc;
  std::fill(damaged.particles.class_id.begin(), damaged.particles.class_id.end(), std::uint8_t{0});
  b.restore(damaged);  // classes are not state: the world derives them from what it restored
  check_class_rule(b);
  CHECK(b.particles().class_id == a.particles().class_id);
  net_b.restore(b, bc);
  clumps_b.restore(b, cc);
  CHECK(b.particles().class_id == a.particles().class_id);
  std::size_t floc = 0, clumped = 0;
  for (const std::uint8_t k : b.particles().class_id) {
    floc += k == static_cast<std::uint8_t>(ParticleClass::flocculated);
    clumped += k == static_cast<std::uint8_t>(ParticleClass::clumped);
  }
  CHECK(floc > 5);
  CHECK(clumped == 2);
}
