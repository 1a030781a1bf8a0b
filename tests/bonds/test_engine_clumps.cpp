// Rigid clumps inside the engine (dem/clump_system.hpp with dem/world.hpp): a clump moves like
// its equivalent single body, merges keep the momenta of a running world, members never
// interact with each other, bonds inside a new clump end.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "bond_test_support.hpp"
#include "engine_test_support.hpp"

using namespace thixodem::dem;
using engine_test::bench_contact;

namespace {

WorldConfig falling_config() {
  WorldConfig c;
  c.gravity = Vec3(0.0, 0.0, -9.81);
  c.dt_s = 2e-5;  // ~45 steps per sphere–floor contact (r = 2 mm, k = 1200 N/m)
  c.skin_m = 5e-4;
  c.threads = 1;
  return c;
}

double rel(const Vec3& a, const Vec3& b, double scale) { return (a - b).norm() / scale; }

// Particles touching particle `seed` (BFS over the current contacts), at most `count`.
std::vector<std::uint32_t> touching_cluster(const World& w, std::uint32_t seed_id, std::size_t count) {
  const std::vector<ContactInfo> contacts = w.contacts();
  std::vector<std::uint32_t> cluster{seed_id};
  for (std::size_t k = 0; k < cluster.size() && cluster.size() < count; ++k)
    for (const ContactInfo& c : contacts) {
      if (!(c.overlap > 0.0)) continue;
      std::uint32_t other;
      if (c.id_i == cluster[k]) other = c.id_j;
      else if (c.id_j == cluster[k]) other = c.id_i;
      else continue;
      if (std::find(cluster.begin(), cluster.end(), other) == cluster.end() &&
          w.particles().clump[w.index_of(other)] < 0 && cluster.size() < count)
        cluster.push_back(other);
    }
  return cluster;
}

}  // namespace

TEST_CASE("engine: a one-sphere clump bounces and rolls and spins on the floor exactly like the free sphere") {
  World w(falling_config(), bench_contact(), bench_contact());
  const double r = 2e-3;
  const Vec3 v0(0.05, -0.02, 0.0), w0(10.0, 30.0, 20.0);
  const Vec3 offset(0.02, 0.0, 0.0);
  w.add_particle(Vec3(0.01, 0.01, r + 2e-3), r, 2897.0, v0, w0);           // free
  w.add_particle(Vec3(0.01, 0.01, r + 2e-3) + offset, r, 2897.0, v0, w0);  // will be the clump
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  ClumpSystem clumps;
  w.add_extension(&clumps);
  w.initialize();
  const std::vector<std::uint32_t> one{1};
  REQUIRE(clumps.merge(w, one) == 0);
  const Particles& p = w.particles();
  double worst_x = 0.0, worst_v = 0.0, worst_w = 0.0;
  int wall_steps = 0;
  for (int k = 0; k < 4000; ++k) {
    w.step();
    const std::uint32_t a = w.index_of(0), b = w.index_of(1);
    worst_x = std::max(worst_x, rel(p.x[b] - offset, p.x[a], r));
    worst_v = std::max(worst_v, rel(p.v[b], p.v[a], v0.norm()));
    worst_w = std::max(worst_w, rel(p.omega[b], p.omega[a], w0.norm()));
    wall_steps += w.contact_stats().particle_wall > 0;
  }
  INFO("x " << worst_x << ", v " << worst_v << ", omega " << worst_w << ", wall steps " << wall_steps);
  CHECK(wall_steps > 200);  // it bounced and then rolled on the floor, with friction
  CHECK(worst_x < 1e-10);
  CHECK(worst_v < 1e-9);
  CHECK(worst_w < 1e-9);
}

TEST_CASE("engine: a two-sphere clump falling flat lands like its equivalent single body") {
  World w(falling_config(), bench_contact(), bench_contact());
  const double r = 2e-3, z0 = r + 3e-3;
  w.add_particle(Vec3(0.01, 0.01, z0), r, 2897.0);  // the equivalent single body
  w.add_particle(Vec3(0.03 - r, 0.01, z0), r, 2897.0);
  w.add_particle(Vec3(0.03 + r, 0.01, z0), r, 2897.0);
  w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  ClumpSystem clumps;
  w.add_extension(&clumps);
  w.initialize();
  const std::vector<std::uint32_t> pair{1, 2};
  clumps.merge(w, pair);
  CHECK(clumps.body(0).mass == Approx(2.0 * w.particles().mass[0]).epsilon(1e-15));
  const double g = 9.81, dt = w.dt_s();
  double worst_z = 0.0, worst_v = 0.0, worst_spin = 0.0, worst_fall = 0.0;
  double v_impact = 0.0, v_rebound = 0.0;
  bool touched = false, released = false;
  for (int k = 1; k <= 3000; ++k) {
    w.step();
    const Particles& p = w.particles();
    const ClumpBody& b = clumps.body(0);
    const std::uint32_t a = w.index_of(0);
    worst_z = std::max(worst_z, std::abs(b.x_com.z() - p.x[a].z()) / r);
    worst_v = std::max(worst_v, std::abs(b.v_com.z() - p.v[a].z()) / 0.3);
    worst_spin = std::max(worst_spin, clump_omega(b).norm());
    const bool contact = w.contact_stats().particle_wall > 0;
    if (!touched && !contact) {  // free fall: velocity Verlet is exact for constant g
      const double t = k * dt;
      worst_fall = std::max(worst_fall, std::abs(b.x_com.z() - (z0 - 0.5 * g * t * t)) / r);
      v_impact = -b.v_com.z();
    }
    if (contact) touched = true;
    if (touched && !contact && !released) {
      released = true;
      v_rebound = b.v_com.z();
    }
  }
  const double e = v_rebound / v_impact;
  const double e_theory = restitution_no_tension(bench_contact().C_n);
  INFO("clump vs single sphere: z " << worst_z << ", v " << worst_v << "; free fall " << worst_fall
                                    << "; spin " << worst_spin << " rad/s; e = " << e
                                    << " (no-tension theory " << e_theory << ")");
  REQUIRE(released);
  CHECK(worst_z < 1e-12);
  CHECK(worst_v < 1e-12);
  CHECK(worst_fall < 1e-12);
  CHECK(worst_spin * r / 0.3 < 1e-10);  // rounding (members placed through the quaternion)
  // ~45 steps per contact: the discrete restitution is within a few per cent of the analytic
  CHECK(e == Approx(e_theory).epsilon(0.03));
}

TEST_CASE("engine: linear and angular momentum survive merges inside a running world") {
  WorldConfig c;
  c.gravity = Vec3::Zero();
  c.dt_s = 2e-5;
  c.skin_m = 5e-4;
  c.threads = 1;
  c.reorder_interval_steps = 200;
  World w(c, bench_contact(), bench_contact());
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 2e-3, spacing = 4.3e-3;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int d = 0; d < 3; ++d)
        w.add_particle(Vec3(a * spacing, b * spacing, d * spacing), r * (0.8 + 0.1 * a), 2897.0,
                       0.08 * Vec3(u(rng), u(rng), u(rng)), 40.0 * Vec3(u(rng), u(rng), u(rng)));
  ClumpSystem clumps;
  w.add_extension(&clumps);
  w.initialize();
  auto scales = [&]() {
    const Particles& p = w.particles();
    double P = 0.0, L = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      P += p.mass[i] * p.v[i].norm();
      L += p.mass[i] * p.x[i].norm() * p.v[i].norm() + p.omega[i].norm() / p.inv_inertia[i];
    }
    return std::pair(P, L);
  };
  const auto [P_scale, L_scale] = scales();
  const engine_test::Momenta m0 = engine_test::momenta(w);
  double worst_P = 0.0, worst_L = 0.0;
  auto track = [&]() {
    const engine_test::Momenta m = engine_test::momenta(w);
    worst_P = std::max(worst_P, (m.P - m0.P).norm() / P_scale);
    worst_L = std::max(worst_L, (m.L - m0.L).norm() / L_scale);
  };
  std::uint64_t pp_contacts = 0;
  for (int k = 0; k < 300; ++k) {
    w.step();
    pp_contacts += w.contact_stats().particle_particle;
    track();
  }
  const std::vector<std::uint32_t> first{0, 1, 3, 4};
  clumps.merge(w, first);
  track();
  const double after_first_P = worst_P, after_first_L = worst_L;
  for (int k = 0; k < 500; ++k) {
    w.step();
    pp_contacts += w.contact_stats().particle_particle;
    track();
  }
  const std::vector<std::uint32_t> second{13, 4, 9, 22};  // 4 brings its whole clump along
  clumps.merge(w, second);
  REQUIRE(clumps.size() == 1);
  CHECK(clumps.body(0).members.size() == 7);
  track();
  for (int k = 0; k < 500; ++k) {
    w.step();
    pp_contacts += w.contact_stats().particle_particle;
    track();
  }
  INFO("P drift " << worst_P << " (at the first merge " << after_first_P << "), L drift "
                  << worst_L << " (" << after_first_L << "), contact-steps " << pp_contacts);
  CHECK(pp_contacts > 100);  // collisions, some with the clumps
  CHECK(worst_P < 1e-13);
  CHECK(worst_L < 1e-13);
}

TEST_CASE("engine: no listed pair and no contact between members of a clump and bonds inside it end") {
  World w(engine_test::pile_config(1), bench_contact(), bench_contact());
  engine_test::add_box_pile(w, 120, 3);
  BondNetwork net(bond_test::series1_law());
  ClumpSystem clumps;
  w.set_bonded_law(&net);
  w.add_extension(&clumps);
  w.initialize();
  w.advance(10000);
  REQUIRE(bond_all_touching_pairs(w, net) > 100);
  // a cluster of touching particles in the middle of the pile
  std::uint32_t seed = 0;
  double best = 1e9;
  for (std::size_t i = 0; i < w.particles().size(); ++i) {
    const double d = (w.particles().x[i] - Vec3(0.015, 0.015, 0.01)).norm();
    if (d < best) {
      best = d;
      seed = w.particles().id[i];
    }
  }
  const std::vector<std::uint32_t> cluster = touching_cluster(w, seed, 6);
  REQUIRE(cluster.size() == 6);
  std::size_t inner_bonds = 0;
  for (std::size_t a = 0; a < cluster.size(); ++a)
    for (std::size_t b = a + 1; b < cluster.size(); ++b)
      inner_bonds += net.find(w, cluster[a], cluster[b]) >= 0;
  REQUIRE(inner_bonds >= 5);  // a BFS tree over touching (= bonded) pairs
  const std::size_t bonds_before = net.size();
  const std::int32_t c = clumps.merge(w, cluster);
  for (const std::uint32_t id : cluster)
    CHECK(w.particles().class_id[w.index_of(id)] == static_cast<std::uint8_t>(ParticleClass::clumped));

  auto member_pairs_listed = [&]() {
    const PairList& l = w.pair_list();
    const Particles& p = w.particles();
    std::size_t found = 0;
    for (std::size_t i = 0; i + 1 < l.offset.size(); ++i)
      for (std::uint32_t e = l.offset[i]; e < l.offset[i + 1]; ++e)
        found += p.clump[i] >= 0 && p.clump[i] == p.clump[l.j[e]];
    return found;
  };
  auto distances = [&]() {
    std::vector<double> d;
    const Particles& p = w.particles();
    for (std::size_t a = 0; a < cluster.size(); ++a)
      for (std::size_t b = a + 1; b < cluster.size(); ++b)
        d.push_back((p.x[w.index_of(cluster[a])] - p.x[w.index_of(cluster[b])]).norm());
    return d;
  };
  w.step();
  CHECK(member_pairs_listed() == 0);
  std::size_t absorbed = 0;
  for (const BondEndRecord& r : net.break_log()) absorbed += r.cause == BondEnd::absorbed_into_clump;
  CHECK(absorbed == inner_bonds);
  CHECK(net.size() <= bonds_before - inner_bonds);
  for (const BondState& b : net.bonds())
    CHECK_FALSE((w.particles().clump[b.i] >= 0 && w.particles().clump[b.i] == w.particles().clump[b.j]));
  const std::vector<double> d0 = distances();
  // push the pile with the piston: the clump is loaded through its members' contacts
  w.set_wall_velocity(*w.find_wall_set("piston"), Vec3(-0.05, 0.0, 0.0));
  double worst = 0.0;
  for (int k = 0; k < 400; ++k) {
    w.step();
    REQUIRE(member_pairs_listed() == 0);
    for (const ContactInfo& ci : w.contacts())
      REQUIRE_FALSE((w.particles().clump[ci.i] >= 0 && w.particles().clump[ci.i] == w.particles().clump[ci.j]));
    const std::vector<double> d = distances();
    for (std::size_t q = 0; q < d.size(); ++q) worst = std::max(worst, std::abs(d[q] - d0[q]));
  }
  INFO("member distance change " << worst << " m");
  CHECK(worst < 1e-13);
  CHECK(clumps.body(static_cast<std::size_t>(c)).v_com.norm() > 0.0);
  // merging two clumps and a free particle: one clump, consecutive indices, consistent marks
  std::uint32_t seed2 = 0;
  best = 1e9;
  for (std::size_t i = 0; i < w.particles().size(); ++i) {
    const double d = (w.particles().x[i] - Vec3(0.005, 0.005, 0.003)).norm();
    if (w.particles().clump[i] < 0 && d < best) {
      best = d;
      seed2 = w.particles().id[i];
    }
  }
  const std::vector<std::uint32_t> other = touching_cluster(w, seed2, 3);
  REQUIRE(other.size() == 3);
  clumps.merge(w, other);
  REQUIRE(clumps.size() == 2);
  const std::vector<std::uint32_t> both{cluster[0], other[0], other[1]};
  clumps.merge(w, both);
  REQUIRE(clumps.size() == 1);
  CHECK(clumps.body(0).members.size() == cluster.size() + other.size());
  for (std::size_t k = 0; k < clumps.body(0).members.size(); ++k)
    CHECK(w.particles().clump[clumps.member_indices(0)[k]] == 0);
  w.advance(20);
  CHECK(member_pairs_listed() == 0);
}

TEST_CASE("engine: bad merges are refused without changing the world") {
  World w(falling_config(), bench_contact(), bench_contact());
  w.add_particle(Vec3(0.01, 0.01, 0.01), 2e-3, 2897.0);
  w.add_particle(Vec3(0.02, 0.01, 0.01), 2e-3, 2897.0);
  ClumpSystem clumps;
  w.add_extension(&clumps);
  const std::vector<std::uint32_t> ids{0, 1};
  CHECK_THROWS_AS(clumps.merge(w, ids), std::logic_error);  // before initialize
  w.initialize();
  const std::vector<std::uint32_t> repeated{0, 0}, unknown{0, 7}, none;
  CHECK_THROWS_AS(clumps.merge(w, repeated), std::invalid_argument);
  CHECK_THROWS_AS(clumps.merge(w, unknown), std::invalid_argument);
  CHECK_THROWS_AS(clumps.merge(w, none), std::invalid_argument);
  CHECK(clumps.size() == 0);
  CHECK(w.particles().clump[0] == -1);
  CHECK(w.particles().clump[1] == -1);
}

TEST_CASE("engine: a merge into an existing clump touches only the bodies involved") {
  // 3 × 4 × 6 spheres apart from each other (no gravity); ids 2k, 2k+1 (k < 30) merged into
  // clump k; ids 60..71 stay free
  WorldConfig c = engine_test::quiet_config(1e-5);
  World w(c, bench_contact(), bench_contact());
  for (int k = 0; k < 72; ++k)
    w.add_particle(Vec3(0.01 * (k % 3), 0.01 * ((k / 3) % 4), 0.01 * (k / 12)), 1.5e-3, 2897.0);
  ClumpSystem clumps;
  w.add_extension(&clumps);
  w.initialize();
  for (std::uint32_t k = 0; k < 30; ++k) {
    const std::vector<std::uint32_t> pair{2 * k, 2 * k + 1};
    REQUIRE(clumps.merge(w, pair) == static_cast<std::int32_t>(k));
    CHECK(clumps.last_merge().members_marked == 2);  // a new clump: its own members only
    CHECK(clumps.last_merge().bodies_moved == 0);
  }
  auto consistent = [&]() {
    const Particles& p = w.particles();
    std::size_t members = 0;
    for (std::size_t b = 0; b < clumps.size(); ++b) {
      REQUIRE(clumps.member_indices(b).size() == clumps.body(b).members.size());
      for (std::size_t m = 0; m < clumps.body(b).members.size(); ++m) {
        const std::uint32_t i = clumps.member_indices(b)[m];
        REQUIRE(p.id[i] == clumps.body(b).members[m].particle_id);
        REQUIRE(p.clump[i] == static_cast<std::int32_t>(b));
        ++members;
      }
    }
    std::size_t marked = 0;
    for (const std::int32_t k : p.clump) marked += k >= 0;
    REQUIRE(marked == members);
  };
  consistent();
  auto same_body = [](const ClumpBody& a, const ClumpBody& b) {
    return a.x_com == b.x_com && a.v_com == b.v_com && a.L == b.L && a.q.coeffs() == b.q.coeffs() &&
           a.members.size() == b.members.size() && a.members.front().particle_id == b.members.front().particle_id;
  };

  // a free particle into clump 5: only the new member is marked, nothing moves
  const std::vector<ClumpBody> before(clumps.bodies().begin(), clumps.bodies().end());
  const std::vector<std::uint32_t> into5{60, 11};
  CHECK(clumps.merge(w, into5) == 5);
  CHECK(clumps.last_merge().members_marked == 1);
  CHECK(clumps.last_merge().bodies_moved == 0);
  CHECK(clumps.size() == 30);
  CHECK(clumps.body(5).members.size() == 3);
  for (std::size_t b = 0; b < clumps.size(); ++b)
    if (b != 5) CHECK(same_body(clumps.body(b), before[b]));
  consistent();

  // clumps 3 and 12 (through one member each) and a free particle: the new body in slot 3, the
  // last body (29) moved into slot 12; marked: clump 12's two members, the free one, and the
  // moved body's two members
  const std::vector<ClumpBody> before2(clumps.bodies().begin(), clumps.bodies().end());
  const std::vector<std::uint32_t> join{24, 7, 61};
  CHECK(clumps.merge(w, join) == 3);
  CHECK(clumps.last_merge().members_marked == 5);
  CHECK(clumps.last_merge().bodies_moved == 1);
  CHECK(clumps.size() == 29);
  CHECK(clumps.body(3).members.size() == 5);
  CHECK(same_body(clumps.body(12), before2[29]));
  for (std::size_t b = 0; b < clumps.size(); ++b)
    if (b != 3 && b != 12) CHECK(same_body(clumps.body(b), before2[b]));
  consistent();
  w.advance(10);  // the rebuild the merges asked for, and steps with the renumbered clumps
  consistent();
  for (std::uint32_t id = 0; id < 72; ++id)
    CHECK(w.class_of_id(id) == (w.clump_of_id(id) >= 0 ? ParticleClass::clumped : ParticleClass::dispersed));
}
