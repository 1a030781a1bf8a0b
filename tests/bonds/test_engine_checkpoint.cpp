// Checkpoint, determinism and output of bonds and clumps in a running world: a loaded, bonded,
// partly clumped pile (piston pushing, bonds breaking, particles renumbered every 100 steps).
#include <catch2/catch.hpp>

#include <H5Cpp.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <unistd.h>

#include "bond_test_support.hpp"
#include "engine_test_support.hpp"
#include "io/bonds_clumps_h5.hpp"
#include "io/hdf5_writer.hpp"

using namespace thixodem::dem;
using engine_test::bench_contact;
using engine_test::bit_equal;
using engine_test::Forwarder;

namespace {

// The scene, with the clumps behind a forwarder so that a restore can put a fresh object in
// their place (the bond network is replaced through World::set_bonded_law).
struct Scene {
  std::unique_ptr<World> w;
  std::unique_ptr<BondNetwork> net;
  std::unique_ptr<ClumpSystem> clumps;
  Forwarder f_clumps;
};

std::vector<std::uint32_t> nearest_free_cluster(const World& w, const Vec3& at, std::size_t count) {
  const Particles& p = w.particles();
  std::uint32_t seed = 0;
  double best = 1e9;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.clump[i] < 0 && (p.x[i] - at).norm() < best) {
      best = (p.x[i] - at).norm();
      seed = p.id[i];
    }
  std::vector<std::uint32_t> c{seed};
  const std::vector<ContactInfo> contacts = w.contacts();
  for (std::size_t k = 0; k < c.size() && c.size() < count; ++k)
    for (const ContactInfo& ci : contacts) {
      if (!(ci.overlap > 0.0) || c.size() >= count) continue;
      const std::uint32_t other = ci.id_i == c[k] ? ci.id_j : ci.id_j == c[k] ? ci.id_i : c[k];
      if (other != c[k] && std::find(c.begin(), c.end(), other) == c.end() &&
          p.clump[w.index_of(other)] < 0)
        c.push_back(other);
    }
  return c;
}

std::unique_ptr<Scene> make_scene(int threads) {
  auto s = std::make_unique<Scene>();
  s->w = std::make_unique<World>(engine_test::pile_config(threads), bench_contact(), bench_contact());
  engine_test::add_lattice_block(*s->w, 6, 6, 4, 2e-3, 11);
  // Table 4's k_n, k_s and σ_c with τ_c = 200 Pa: the randomly shaken block then loses bonds
  // progressively (with 22 Pa it loses all in ~100 steps, with 500 Pa none)
  BondLaw law = bond_test::series1_law();
  law.tau_c = 200.0;
  s->net = std::make_unique<BondNetwork>(law);
  s->clumps = std::make_unique<ClumpSystem>();
  s->f_clumps.target = s->clumps.get();
  s->w->set_bonded_law(s->net.get());
  s->w->add_extension(&s->f_clumps);
  s->w->initialize();
  bond_all_touching_pairs(*s->w, *s->net);
  s->clumps->merge(*s->w, nearest_free_cluster(*s->w, Vec3(0.012, 0.012, 0.008), 5));
  s->clumps->merge(*s->w, nearest_free_cluster(*s->w, Vec3(0.004, 0.02, 0.002), 3));
  s->w->set_wall_velocity(*s->w->find_wall_set("piston"), Vec3(-0.05, 0.0, 0.0));
  return s;
}

bool same_bonds(std::span<const BondState> a, std::span<const BondState> b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const BondState &x = a[k], &y = b[k];
    const bool eq = x.i == y.i && x.j == y.j && x.status == y.status &&
                    x.break_mode == y.break_mode && x.radius == y.radius && x.area == y.area &&
                    x.I == y.I && x.J == y.J && x.created_s == y.created_s &&
                    x.broken_s == y.broken_s && x.F_n == y.F_n && x.F_s == y.F_s &&
                    x.M_n == y.M_n && x.M_s == y.M_s && x.normal == y.normal;
    if (!eq) return false;
  }
  return true;
}

bool same_bodies(std::span<const ClumpBody> a, std::span<const ClumpBody> b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const ClumpBody &x = a[k], &y = b[k];
    bool eq = x.mass == y.mass && x.x_com == y.x_com && x.v_com == y.v_com &&
              x.q.coeffs() == y.q.coeffs() && x.principal_moments == y.principal_moments &&
              x.L == y.L && x.force == y.force && x.torque == y.torque &&
              x.members.size() == y.members.size();
    for (std::size_t m = 0; eq && m < x.members.size(); ++m)
      eq = x.members[m].particle_id == y.members[m].particle_id &&
           x.members[m].radius == y.members[m].radius && x.members[m].mass == y.members[m].mass &&
           x.members[m].offset_body == y.members[m].offset_body;
    if (!eq) return false;
  }
  return true;
}

bool same_particles(const World& a, const World& b) {
  const Particles &p = a.particles(), &q = b.particles();
  return bit_equal(p.x, q.x) && bit_equal(p.v, q.v) && bit_equal(p.omega, q.omega) &&
         bit_equal(p.force, q.force) && bit_equal(p.torque, q.torque) && p.id == q.id &&
         p.clump == q.clump && p.class_id == q.class_id;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("thixodem_bonds_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace

TEST_CASE("engine: checkpoint of bonds and clumps round-trips bit-exactly through HDF5") {
  constexpr int S = 200, N = 300;
  auto a = make_scene(1);
  auto b = make_scene(1);
  a->w->advance(S);
  b->w->advance(S);
  REQUIRE(same_particles(*a->w, *b->w));  // deterministic replay up to the checkpoint
  const std::filesystem::path file = temp_file("checkpoint.h5");
  thixodem::io::save_bonds_clumps_checkpoint(file, *a->w, a->net.get(), a->clumps.get());
  const BondNetworkCheckpoint mem_net = a->net->checkpoint(*a->w);
  const ClumpSystemCheckpoint mem_clumps = a->clumps->checkpoint();
  const std::size_t log_at_checkpoint = a->net->break_log().size();

  // A: save and continue
  a->w->advance(N);
  // B: fresh objects, state only from the file, then continue
  const thixodem::io::BondsClumpsCheckpoint loaded = thixodem::io::load_bonds_clumps_checkpoint(file);
  std::filesystem::remove(file);
  REQUIRE(loaded.bonds);
  REQUIRE(loaded.clumps);
  CHECK(loaded.bonds->law.k_n == mem_net.law.k_n);
  CHECK(same_bonds(loaded.bonds->bonds, mem_net.bonds));
  CHECK(loaded.bonds->log == mem_net.log);
  CHECK(same_bodies(loaded.clumps->bodies, mem_clumps.bodies));
  auto net2 = std::make_unique<BondNetwork>(BondLaw{1.0, 1.0, 1.0, 1.0, 1.0});  // any law
  auto clumps2 = std::make_unique<ClumpSystem>();
  net2->restore(*b->w, *loaded.bonds);
  clumps2->restore(*b->w, *loaded.clumps);
  b->w->set_bonded_law(net2.get());
  b->f_clumps.target = clumps2.get();
  b->w->advance(N);

  INFO("bonds at the checkpoint " << mem_net.bonds.size() << ", breaks after it "
                                  << a->net->break_log().size() - log_at_checkpoint
                                  << ", renumberings " << a->w->reorder_count());
  CHECK(a->net->break_log().size() > log_at_checkpoint + 5);  // the test continues through breaks
  CHECK(a->w->reorder_count() >= 2);  // the first at initialize, at least one with bonds
  CHECK(same_particles(*a->w, *b->w));
  CHECK(same_bonds(a->net->bonds(), net2->bonds()));
  CHECK(a->net->break_log() == net2->break_log());
  CHECK(same_bodies(a->clumps->bodies(), clumps2->bodies()));
}

TEST_CASE("engine: bonds and clumps are deterministic with 1 and with 2 threads") {
  // (1-thread replays are bit-identical: the checkpoint test relies on it.) Kept short: on a
  // loaded 2-core machine every OpenMP region of a 2-thread run can cost a scheduler slice.
  constexpr int N = 150;
  std::vector<std::unique_ptr<Scene>> runs;
  for (const int threads : {1, 2, 2}) {
    runs.push_back(make_scene(threads));
    runs.back()->w->advance(N);
  }
  REQUIRE(runs[1]->w->threads() == 2);
  CHECK(runs[1]->net->break_log().size() > 10);
  CHECK(same_particles(*runs[1]->w, *runs[2]->w));
  CHECK(same_bonds(runs[1]->net->bonds(), runs[2]->net->bonds()));
  CHECK(runs[1]->net->break_log() == runs[2]->net->break_log());
  CHECK(same_bodies(runs[1]->clumps->bodies(), runs[2]->clumps->bodies()));
  // 1 against 2 threads: the same physics up to the order of the floating-point sums
  double worst = 0.0;
  const Particles &p1 = runs[0]->w->particles(), &p2 = runs[1]->w->particles();
  for (std::size_t i = 0; i < p1.size(); ++i)
    worst = std::max(worst, (p1.x[i] - p2.x[runs[1]->w->index_of(p1.id[i])]).norm());
  INFO("max position difference 1 vs 2 threads " << worst << " m; breaks "
                                                 << runs[0]->net->break_log().size() << " vs "
                                                 << runs[1]->net->break_log().size());
  CHECK(worst < 1e-6);
}

TEST_CASE("engine: bond network and break log and clumps and particle state in an HDF5 snapshot with its XDMF grid") {
  auto s = make_scene(1);
  s->w->advance(100);
  const World& w = *s->w;
  const BondNetwork& net = *s->net;
  REQUIRE(net.size() > 50);
  REQUIRE(!net.break_log().empty());
  const std::filesystem::path file = temp_file("snapshot.h5");
  const std::size_t N = w.particles().size();
  {
    H5::H5File f(file.string(), H5F_ACC_TRUNC);
    H5::Group snap = f.createGroup("snapshot_000100");
    H5::Group particles = snap.createGroup("particles");
    std::vector<double> x;  // positions by particle id, as a snapshot writer could order them
    x.resize(3 * N);
    for (std::size_t i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) x[3 * w.particles().id[i] + static_cast<std::size_t>(c)] = w.particles().x[i][c];
    thixodem::io::write_dataset_2d(particles, "x", x, N, 3);
    thixodem::io::write_particle_state(particles, w, thixodem::io::ParticleRows::by_id);
    thixodem::io::write_bond_network(snap, w, net, thixodem::io::ParticleRows::by_id);
    thixodem::io::write_break_log(snap, net);
    thixodem::io::write_clumps(snap, w, *s->clumps);
  }
  const std::string grid = thixodem::io::xdmf_bond_network_grid(
      "snapshot.h5", "/snapshot_000100/bonds", "/snapshot_000100/particles/x", N, net.size());
  const std::string attrs =
      thixodem::io::xdmf_particle_state_attributes("snapshot.h5", "/snapshot_000100/particles", N);
  CHECK(grid.find("TopologyType=\"Polyline\"") != std::string::npos);
  CHECK(thixodem::io::xdmf_bond_network_grid("f.h5", "/b", "/x", N, 0).empty());

  H5::H5File f(file.string(), H5F_ACC_RDONLY);
  // every DataItem names a dataset that exists with the dimensions it states
  const std::regex item("Dimensions=\"([0-9 ]+)\"[^>]*>snapshot\\.h5:([^<]+)</DataItem>");
  std::size_t items = 0;
  const std::string xml = grid + attrs;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), item); it != std::sregex_iterator(); ++it) {
    ++items;
    const std::string path = (*it)[2];
    INFO(path);
    H5::DataSet ds = f.openDataSet(path);
    const H5::DataSpace sp = ds.getSpace();
    hsize_t dims[2] = {0, 0};
    const int rank = sp.getSimpleExtentDims(dims);
    std::ostringstream d;
    d << dims[0];
    if (rank == 2) d << " " << dims[1];
    CHECK(d.str() == std::string((*it)[1]));
  }
  CHECK(items == 9);  // topology, geometry, 5 bond attributes, 2 particle attributes
  // the polyline's node rows are the bonded particles' rows
  const H5::Group bonds = f.openGroup("/snapshot_000100/bonds");
  std::vector<std::uint32_t> nodes(2 * net.size());
  bonds.openDataSet("nodes").read(nodes.data(), H5::PredType::NATIVE_UINT32);
  const std::vector<double> xs = thixodem::io::read_dataset(f.openGroup("/snapshot_000100/particles"), "x");
  const std::vector<double> ratio = thixodem::io::read_dataset(bonds, "sigma_ratio");
  for (std::size_t s2 = 0; s2 < net.size(); ++s2) {
    const BondState& b = net.bonds()[s2];
    const Vec3 xi(xs[3 * nodes[2 * s2]], xs[3 * nodes[2 * s2] + 1], xs[3 * nodes[2 * s2] + 2]);
    const Vec3 xj(xs[3 * nodes[2 * s2 + 1]], xs[3 * nodes[2 * s2 + 1] + 1], xs[3 * nodes[2 * s2 + 1] + 2]);
    REQUIRE(xi == w.particles().x[b.i]);
    REQUIRE(xj == w.particles().x[b.j]);
    REQUIRE(ratio[s2] == bond_stress(b, net.law()).sigma_ratio);
  }
  // particle state by id
  std::vector<std::int32_t> state(N), clump(N);
  f.openDataSet("/snapshot_000100/particles/state").read(state.data(), H5::PredType::NATIVE_INT32);
  f.openDataSet("/snapshot_000100/particles/clump").read(clump.data(), H5::PredType::NATIVE_INT32);
  std::size_t clumped = 0, flocculated = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const std::uint32_t id = w.particles().id[i];
    CHECK(state[id] == w.particles().class_id[i]);
    CHECK(clump[id] == w.particles().clump[i]);
    clumped += state[id] == 2;
    flocculated += state[id] == 1;
  }
  CHECK(clumped == 8);
  CHECK(flocculated > 50);
  // the snapshot's groups are a checkpoint too
  const thixodem::io::BondsClumpsCheckpoint back =
      thixodem::io::read_bonds_clumps(f.openGroup("/snapshot_000100"));
  REQUIRE(back.bonds);
  REQUIRE(back.clumps);
  CHECK(same_bonds(back.bonds->bonds, net.checkpoint(w).bonds));
  CHECK(back.bonds->log == net.break_log());
  CHECK(same_bodies(back.clumps->bodies, s->clumps->bodies()));
  f.close();
  std::filesystem::remove(file);
}

TEST_CASE("engine: the snapshot hook puts bonds and clumps into the DEM output and the bond network into its XDMF") {
  auto s = make_scene(1);
  s->w->advance(50);
  const std::filesystem::path dir = temp_file("dem_output");
  std::filesystem::remove_all(dir);
  thixodem::io::BondsClumpsSnapshotHook hook(s->net.get(), s->clumps.get());
  thixodem::io::DemOutputFiles files;
  std::size_t bonds_at_last = 0;
  {
    thixodem::io::DemOutput out(dir, *s->w, thixodem::io::DemOutputInfo{});
    out.add_hook(&hook);
    out.snapshot(*s->w);
    s->w->advance(50);
    out.record(*s->w);
    bonds_at_last = s->net->size();
    out.snapshot(*s->w);
    files = out.finish(*s->w);
  }
  REQUIRE(bonds_at_last > 0);
  std::ifstream in(files.xdmf);
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  CHECK(xml.find("TopologyType=\"Polyline\"") != std::string::npos);
  // every bond-grid DataItem names a dataset of the final file with the stated dimensions
  H5::H5File f(files.h5.string(), H5F_ACC_RDONLY);
  const std::regex item("Dimensions=\"([0-9 ]+)\"[^>]*>" + files.h5.filename().string() +
                        ":(/snapshots/[0-9]+/(bonds/[A-Za-z_]+|position_m))</DataItem>");
  std::size_t items = 0;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), item); it != std::sregex_iterator(); ++it) {
    ++items;
    const H5::DataSpace sp = f.openDataSet((*it)[2]).getSpace();
    hsize_t dims[2] = {0, 0};
    const int rank = sp.getSimpleExtentDims(dims);
    CHECK((rank == 2 ? std::to_string(dims[0]) + " " + std::to_string(dims[1]) : std::to_string(dims[0])) ==
          std::string((*it)[1]));
  }
  CHECK(items >= 14);  // two snapshots × (topology, geometry, 5 attributes): the 2nd snapshot's
  const thixodem::io::BondsClumpsCheckpoint back =
      thixodem::io::read_bonds_clumps(f.openGroup("/snapshots/000001"));
  REQUIRE(back.bonds);
  CHECK(back.bonds->bonds.size() == bonds_at_last);
  CHECK(same_bonds(back.bonds->bonds, s->net->checkpoint(*s->w).bonds));
  REQUIRE(back.clumps);
  CHECK(same_bodies(back.clumps->bodies, s->clumps->bodies()));
  f.close();
  std::filesystem::remove_all(dir);
}
