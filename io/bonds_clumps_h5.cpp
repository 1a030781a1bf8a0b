// HDF5/XDMF of bonds and clumps (format in io/bonds_clumps_h5.hpp, docs/BONDS_CLUMPS.md §7.10).
#include "io/bonds_clumps_h5.hpp"

#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "dem/world.hpp"
#include "io/atomic_file.hpp"
#include "io/hdf5_writer.hpp"
#include "io/sealed_file.hpp"

namespace thixodem::io {
namespace {

using dem::Vec3;

// rows × cols (cols = 0: one-dimensional). Large datasets chunked + deflated (lossless), as
// io/hdf5_writer.cpp does for doubles.
template <class T>
void write_array(H5::Group& g, const std::string& name, const std::vector<T>& v, std::size_t rows,
                 std::size_t cols = 0) {
  const hsize_t dims[2] = {rows, cols};
  const int rank = cols == 0 ? 1 : 2;
  H5::DataSpace space(rank, dims);
  H5::DSetCreatPropList props;
  if (v.size() >= 4096) {
    hsize_t chunk[2] = {std::min<hsize_t>(rows, 65536), cols};
    props.setChunk(rank, chunk);
    props.setDeflate(4);
  }
  H5::DataSet ds = g.createDataSet(name, h5_type<T>(), space, props);
  if (!v.empty()) ds.write(v.data(), h5_type<T>());
}

template <class T>
std::vector<T> read_array(const H5::Group& g, const std::string& name, std::size_t expected) {
  H5::DataSet ds = g.openDataSet(name);
  // only the type write_array stores (a damaged type can make HDF5 convert bits from beyond
  // each element, io::read_number_attribute)
  if (!(ds.getDataType() == h5_type<T>()))
    throw std::runtime_error("HDF5 dataset '" + name + "' does not hold the element type thixodem writes");
  const auto n = static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints());
  if (n != expected)
    throw std::runtime_error("HDF5 dataset '" + name + "' has " + std::to_string(n) +
                             " values, expected " + std::to_string(expected));
  std::vector<T> v(n);
  if (n) ds.read(v.data(), h5_type<T>());
  return v;
}

std::size_t dataset_size(const H5::Group& g, const std::string& name) {
  return static_cast<std::size_t>(g.openDataSet(name).getSpace().getSimpleExtentNpoints());
}

double read_double_attribute(const H5::H5Object& o, const std::string& name) { return read_number_attribute(o, name); }

void append(std::vector<double>& out, const Vec3& v) {
  out.push_back(v.x());
  out.push_back(v.y());
  out.push_back(v.z());
}
Vec3 vec_at(const std::vector<double>& a, std::size_t k) {
  return Vec3(a[3 * k], a[3 * k + 1], a[3 * k + 2]);
}

std::uint32_t row_of(const dem::World& w, std::uint32_t index, ParticleRows rows) {
  return rows == ParticleRows::by_id ? w.particles().id[index] : index;
}

const char* cause_legend() {
  return "1 tensile, 2 shear, 3 tensile_and_shear, 4 separated beyond list reach, "
         "5 absorbed into clump, 6 deleted";
}

// --- bonds ---------------------------------------------------------------------------------

void write_bonds_group(H5::Group& parent, const dem::BondLaw& law,
                       std::span<const dem::BondState> bonds, const dem::World* world,
                       ParticleRows rows) {
  H5::Group g = parent.createGroup("bonds");
  write_attribute(g, "k_n_N_per_m", law.k_n);
  write_attribute(g, "k_s_N_per_m", law.k_s);
  write_attribute(g, "sigma_c_Pa", law.sigma_c);
  write_attribute(g, "tau_c_Pa", law.tau_c);
  write_attribute(g, "radius_coefficient", law.radius_coefficient);
  write_attribute(g, "count", static_cast<double>(bonds.size()));
  write_attribute(g, "convention",
                  std::string("n from particle id_i to id_j; loads on j; F_n > 0 compressive; "
                              "k_n, k_s point stiffnesses (audit convention 5)"));
  const std::size_t B = bonds.size();
  std::vector<std::uint32_t> id_i, id_j, nodes;
  std::vector<std::uint8_t> status, mode, touching;
  std::vector<double> radius, area, I, J, created, broken, F_n, F_s, M_n, M_s, normal;
  std::vector<double> sigma, tau, sigma_ratio, tau_ratio;
  for (const dem::BondState& b : bonds) {
    if (world) {  // live network: i, j are current indices
      const dem::Particles& p = world->particles();
      id_i.push_back(p.id[b.i]);
      id_j.push_back(p.id[b.j]);
      nodes.push_back(row_of(*world, b.i, rows));
      nodes.push_back(row_of(*world, b.j, rows));
      const double dist = (p.x[b.j] - p.x[b.i]).norm();
      touching.push_back(static_cast<std::uint8_t>(p.radius[b.i] + p.radius[b.j] - dist > 0.0));
    } else {  // checkpoint: i, j are persistent ids already
      id_i.push_back(b.i);
      id_j.push_back(b.j);
    }
    status.push_back(static_cast<std::uint8_t>(b.status));
    mode.push_back(static_cast<std::uint8_t>(b.break_mode));
    radius.push_back(b.radius);
    area.push_back(b.area);
    I.push_back(b.I);
    J.push_back(b.J);
    created.push_back(b.created_s);
    broken.push_back(b.broken_s);
    F_n.push_back(b.F_n);
    append(F_s, b.F_s);
    M_n.push_back(b.M_n);
    append(M_s, b.M_s);
    append(normal, b.normal);
    const dem::BondStress st = dem::bond_stress(b, law);
    sigma.push_back(st.sigma);
    tau.push_back(st.tau);
    sigma_ratio.push_back(st.sigma_ratio);
    tau_ratio.push_back(st.tau_ratio);
  }
  write_array(g, "id_i", id_i, B);
  write_array(g, "id_j", id_j, B);
  write_array(g, "status", status, B);
  write_array(g, "break_mode", mode, B);
  write_array(g, "radius_m", radius, B);
  write_array(g, "area_m2", area, B);
  write_array(g, "I_m4", I, B);
  write_array(g, "J_m4", J, B);
  write_array(g, "created_s", created, B);
  write_array(g, "broken_s", broken, B);
  write_array(g, "F_n_N", F_n, B);
  write_array(g, "F_s_N", F_s, B, 3);
  write_array(g, "M_n_Nm", M_n, B);
  write_array(g, "M_s_Nm", M_s, B, 3);
  write_array(g, "normal", normal, B, 3);
  write_array(g, "sigma_Pa", sigma, B);
  write_array(g, "tau_Pa", tau, B);
  write_array(g, "sigma_ratio", sigma_ratio, B);
  write_array(g, "tau_ratio", tau_ratio, B);
  if (world) {
    write_array(g, "nodes", nodes, B, 2);
    write_array(g, "touching", touching, B);
  }
}

void write_log_group(H5::Group& parent, const std::vector<dem::BondEndRecord>& log) {
  H5::Group g = parent.createGroup("break_log");
  write_attribute(g, "cause_names", std::string(cause_legend()));
  write_attribute(g, "count", static_cast<double>(log.size()));
  const std::size_t K = log.size();
  std::vector<double> t, sr, tr, fn, fs, mn, ms, created, point;
  std::vector<std::uint32_t> id_i, id_j;
  std::vector<std::uint8_t> cause;
  for (const dem::BondEndRecord& r : log) {
    t.push_back(r.t_s);
    id_i.push_back(r.id_i);
    id_j.push_back(r.id_j);
    cause.push_back(static_cast<std::uint8_t>(r.cause));
    sr.push_back(r.sigma_ratio);
    tr.push_back(r.tau_ratio);
    fn.push_back(r.F_n);
    fs.push_back(r.F_s);
    mn.push_back(r.M_n);
    ms.push_back(r.M_s);
    created.push_back(r.created_s);
    append(point, r.point);
  }
  write_array(g, "t_s", t, K);
  write_array(g, "id_i", id_i, K);
  write_array(g, "id_j", id_j, K);
  write_array(g, "cause", cause, K);
  write_array(g, "sigma_ratio", sr, K);
  write_array(g, "tau_ratio", tr, K);
  write_array(g, "F_n_N", fn, K);
  write_array(g, "F_s_N", fs, K);
  write_array(g, "M_n_Nm", mn, K);
  write_array(g, "M_s_Nm", ms, K);
  write_array(g, "created_s", created, K);
  write_array(g, "point_m", point, K, 3);
}

dem::BondNetworkCheckpoint read_bonds_group(const H5::Group& parent) {
  dem::BondNetworkCheckpoint c;
  const H5::Group g = parent.openGroup("bonds");
  c.law.k_n = read_double_attribute(g, "k_n_N_per_m");
  c.law.k_s = read_double_attribute(g, "k_s_N_per_m");
  c.law.sigma_c = read_double_attribute(g, "sigma_c_Pa");
  c.law.tau_c = read_double_attribute(g, "tau_c_Pa");
  c.law.radius_coefficient = read_double_attribute(g, "radius_coefficient");
  const std::size_t B = dataset_size(g, "id_i");
  const auto id_i = read_array<std::uint32_t>(g, "id_i", B);
  const auto id_j = read_array<std::uint32_t>(g, "id_j", B);
  const auto status = read_array<std::uint8_t>(g, "status", B);
  const auto mode = read_array<std::uint8_t>(g, "break_mode", B);
  const auto radius = read_array<double>(g, "radius_m", B);
  const auto area = read_array<double>(g, "area_m2", B);
  const auto I = read_array<double>(g, "I_m4", B);
  const auto J = read_array<double>(g, "J_m4", B);
  const auto created = read_array<double>(g, "created_s", B);
  const auto broken = read_array<double>(g, "broken_s", B);
  const auto F_n = read_array<double>(g, "F_n_N", B);
  const auto F_s = read_array<double>(g, "F_s_N", 3 * B);
  const auto M_n = read_array<double>(g, "M_n_Nm", B);
  const auto M_s = read_array<double>(g, "M_s_Nm", 3 * B);
  const auto normal = read_array<double>(g, "normal", 3 * B);
  c.bonds.resize(B);
  for (std::size_t k = 0; k < B; ++k) {
    dem::BondState& b = c.bonds[k];
    b.i = id_i[k];
    b.j = id_j[k];
    b.status = static_cast<dem::BondStatus>(status[k]);
    b.break_mode = static_cast<dem::BreakMode>(mode[k]);
    b.radius = radius[k];
    b.area = area[k];
    b.I = I[k];
    b.J = J[k];
    b.created_s = created[k];
    b.broken_s = broken[k];
    b.F_n = F_n[k];
    b.F_s = vec_at(F_s, k);
    b.M_n = M_n[k];
    b.M_s = vec_at(M_s, k);
    b.normal = vec_at(normal, k);
  }
  if (parent.nameExists("break_log")) {
    const H5::Group lg = parent.openGroup("break_log");
    const std::size_t K = dataset_size(lg, "t_s");
    const auto t = read_array<double>(lg, "t_s", K);
    const auto li = read_array<std::uint32_t>(lg, "id_i", K);
    const auto lj = read_array<std::uint32_t>(lg, "id_j", K);
    const auto cause = read_array<std::uint8_t>(lg, "cause", K);
    const auto sr = read_array<double>(lg, "sigma_ratio", K);
    const auto tr = read_array<double>(lg, "tau_ratio", K);
    const auto fn = read_array<double>(lg, "F_n_N", K);
    const auto fs = read_array<double>(lg, "F_s_N", K);
    const auto mn = read_array<double>(lg, "M_n_Nm", K);
    const auto ms = read_array<double>(lg, "M_s_Nm", K);
    const auto cr = read_array<double>(lg, "created_s", K);
    const auto pt = read_array<double>(lg, "point_m", 3 * K);
    c.log.resize(K);
    for (std::size_t k = 0; k < K; ++k) {
      dem::BondEndRecord& r = c.log[k];
      r.t_s = t[k];
      r.id_i = li[k];
      r.id_j = lj[k];
      r.cause = static_cast<dem::BondEnd>(cause[k]);
      r.sigma_ratio = sr[k];
      r.tau_ratio = tr[k];
      r.F_n = fn[k];
      r.F_s = fs[k];
      r.M_n = mn[k];
      r.M_s = ms[k];
      r.created_s = cr[k];
      r.point = vec_at(pt, k);
    }
  }
  return c;
}

// --- clumps --------------------------------------------------------------------------------

void write_clumps_group(H5::Group& parent, std::span<const dem::ClumpBody> bodies) {
  H5::Group g = parent.createGroup("clumps");
  write_attribute(g, "count", static_cast<double>(bodies.size()));
  write_attribute(g, "convention",
                  std::string("q_wxyz rotates the principal (body) frame to the world frame; "
                              "L about x_com, world frame; member offsets in the body frame"));
  const std::size_t C = bodies.size();
  std::vector<double> mass, x, v, q, I, L, F, T, w;
  std::vector<std::uint64_t> begin{0};
  std::vector<std::uint32_t> member_id, member_clump;
  std::vector<double> member_r, member_m, member_d;
  for (std::size_t c = 0; c < C; ++c) {
    const dem::ClumpBody& b = bodies[c];
    mass.push_back(b.mass);
    append(x, b.x_com);
    append(v, b.v_com);
    q.push_back(b.q.w());
    q.push_back(b.q.x());
    q.push_back(b.q.y());
    q.push_back(b.q.z());
    append(I, b.principal_moments);
    append(L, b.L);
    append(F, b.force);
    append(T, b.torque);
    append(w, dem::clump_omega(b));
    for (const dem::ClumpMember& m : b.members) {
      member_id.push_back(m.particle_id);
      member_clump.push_back(static_cast<std::uint32_t>(c));
      member_r.push_back(m.radius);
      member_m.push_back(m.mass);
      append(member_d, m.offset_body);
    }
    begin.push_back(member_id.size());
  }
  const std::size_t M = member_id.size();
  write_array(g, "mass_kg", mass, C);
  write_array(g, "x_com_m", x, C, 3);
  write_array(g, "v_com_m_s", v, C, 3);
  write_array(g, "q_wxyz", q, C, 4);
  write_array(g, "principal_moments_kg_m2", I, C, 3);
  write_array(g, "L_kg_m2_s", L, C, 3);
  write_array(g, "force_N", F, C, 3);
  write_array(g, "torque_Nm", T, C, 3);
  write_array(g, "omega_rad_s", w, C, 3);
  write_array(g, "member_begin", begin, C + 1);
  write_array(g, "member_id", member_id, M);
  write_array(g, "member_clump", member_clump, M);
  write_array(g, "member_radius_m", member_r, M);
  write_array(g, "member_mass_kg", member_m, M);
  write_array(g, "member_offset_body_m", member_d, M, 3);
}

dem::ClumpSystemCheckpoint read_clumps_group(const H5::Group& parent) {
  const H5::Group g = parent.openGroup("clumps");
  const std::size_t C = dataset_size(g, "mass_kg");
  const auto mass = read_array<double>(g, "mass_kg", C);
  const auto x = read_array<double>(g, "x_com_m", 3 * C);
  const auto v = read_array<double>(g, "v_com_m_s", 3 * C);
  const auto q = read_array<double>(g, "q_wxyz", 4 * C);
  const auto I = read_array<double>(g, "principal_moments_kg_m2", 3 * C);
  const auto L = read_array<double>(g, "L_kg_m2_s", 3 * C);
  const auto F = read_array<double>(g, "force_N", 3 * C);
  const auto T = read_array<double>(g, "torque_Nm", 3 * C);
  const auto begin = read_array<std::uint64_t>(g, "member_begin", C + 1);
  const std::size_t M = dataset_size(g, "member_id");
  if (begin.back() != M) throw std::runtime_error("HDF5 clumps: member_begin does not match member_id");
  const auto id = read_array<std::uint32_t>(g, "member_id", M);
  const auto r = read_array<double>(g, "member_radius_m", M);
  const auto m = read_array<double>(g, "member_mass_kg", M);
  const auto d = read_array<double>(g, "member_offset_body_m", 3 * M);
  dem::ClumpSystemCheckpoint c;
  c.bodies.resize(C);
  for (std::size_t k = 0; k < C; ++k) {
    dem::ClumpBody& b = c.bodies[k];
    b.mass = mass[k];
    b.x_com = vec_at(x, k);
    b.v_com = vec_at(v, k);
    b.q = Eigen::Quaterniond(q[4 * k], q[4 * k + 1], q[4 * k + 2], q[4 * k + 3]);
    b.principal_moments = vec_at(I, k);
    b.L = vec_at(L, k);
    b.force = vec_at(F, k);
    b.torque = vec_at(T, k);
    if (begin[k + 1] < begin[k]) throw std::runtime_error("HDF5 clumps: member_begin decreases");
    for (std::uint64_t e = begin[k]; e < begin[k + 1]; ++e)
      b.members.push_back({id[e], r[e], m[e], vec_at(d, e)});
  }
  return c;
}

std::string data_item(const std::string& dims, const char* number_type, int precision,
                      const std::string& h5_file, const std::string& path) {
  std::ostringstream s;
  s << "<DataItem Dimensions=\"" << dims << "\" NumberType=\"" << number_type
    << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << h5_file << ":" << path
    << "</DataItem>";
  return s.str();
}

}  // namespace

// ---- snapshot pieces ------------------------------------------------------------------------

void write_bond_network(H5::Group& parent, const dem::World& world, const dem::BondNetwork& net,
                        ParticleRows rows) {
  write_bonds_group(parent, net.law(), net.bonds(), &world, rows);
}

void write_break_log(H5::Group& parent, const dem::BondNetwork& net) {
  write_log_group(parent, net.break_log());
}

void write_clumps(H5::Group& parent, const dem::World& /*world*/, const dem::ClumpSystem& clumps) {
  write_clumps_group(parent, clumps.bodies());
}

void write_particle_state(H5::Group& particles, const dem::World& world, ParticleRows rows) {
  const dem::Particles& p = world.particles();
  const std::size_t n = p.size();
  std::vector<std::int32_t> state(n), clump(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t row = row_of(world, static_cast<std::uint32_t>(i), rows);
    state[row] = p.class_id[i];
    clump[row] = p.clump[i];
  }
  write_array(particles, "state", state, n);
  write_array(particles, "clump", clump, n);
  H5::DataSet ds = particles.openDataSet("state");
  write_attribute(ds, "legend", std::string("0 dispersed, 1 flocculated (bonded), 2 clumped"));
}

// ---- checkpoint -----------------------------------------------------------------------------

BondsClumpsCheckpoint read_bonds_clumps(const H5::Group& parent) {
  BondsClumpsCheckpoint c;
  if (parent.nameExists("bonds")) c.bonds = read_bonds_group(parent);
  if (parent.nameExists("clumps")) c.clumps = read_clumps_group(parent);
  return c;
}

void save_bonds_clumps_checkpoint(const std::filesystem::path& file, const dem::World& world,
                                  const dem::BondNetwork* net, const dem::ClumpSystem* clumps) {
  write_h5_atomically(file, [&](H5::H5File& f) {
    write_provenance(f, "");
    write_attribute(f, "time_s", world.time_s());
    write_attribute(f, "step", static_cast<double>(world.step_count()));
    H5::Group root = f.openGroup("/");
    if (net) {
      // stored as persistent ids, exactly as BondNetwork::checkpoint gives them
      const dem::BondNetworkCheckpoint c = net->checkpoint(world);
      write_bonds_group(root, c.law, c.bonds, nullptr, ParticleRows::by_id);
      write_log_group(root, c.log);
    }
    if (clumps) write_clumps_group(root, clumps->bodies());
  });
}

BondsClumpsCheckpoint load_bonds_clumps_checkpoint(const std::filesystem::path& file) {
  const std::vector<char> bytes = read_sealed_file(file, "checkpoint");  // refused unless intact
  H5::H5File f = open_file_image(bytes.data(), bytes.size());
  const H5::Group root = f.openGroup("/");
  return read_bonds_clumps(root);
}

// ---- the DemOutput hook -------------------------------------------------------------------

DemSnapshotXdmf BondsClumpsSnapshotHook::write(H5::Group& snapshot, const dem::World& world,
                                               const std::string& h5_name,
                                               const std::string& snapshot_path,
                                               std::size_t particles) {
  DemSnapshotXdmf x;
  if (net_) {
    write_bond_network(snapshot, world, *net_, ParticleRows::by_id);
    write_break_log(snapshot, *net_);
    x.grids = xdmf_bond_network_grid(h5_name, snapshot_path + "/bonds",
                                     snapshot_path + "/position_m", particles, net_->size());
  }
  if (clumps_) write_clumps(snapshot, world, *clumps_);
  return x;
}

// ---- XDMF -----------------------------------------------------------------------------------

std::string xdmf_bond_network_grid(const std::string& h5_file, const std::string& bonds_group,
                                   const std::string& positions, std::size_t particle_count,
                                   std::size_t bond_count, const std::string& grid_name) {
  if (bond_count == 0) return "";
  const std::string B = std::to_string(bond_count);
  const std::string N = std::to_string(particle_count);
  std::ostringstream s;
  s << "<Grid Name=\"" << grid_name << "\" GridType=\"Uniform\">\n"
    << "  <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" NumberOfElements=\"" << B
    << "\">\n    " << data_item(B + " 2", "UInt", 4, h5_file, bonds_group + "/nodes")
    << "\n  </Topology>\n"
    << "  <Geometry GeometryType=\"XYZ\">\n    "
    << data_item(N + " 3", "Float", 8, h5_file, positions) << "\n  </Geometry>\n";
  const char* scalars[][2] = {{"sigma_ratio", "sigma_ratio"},
                              {"tau_ratio", "tau_ratio"},
                              {"F_n_N", "F_n_N"},
                              {"touching", "touching"}};
  for (const auto& a : scalars) {
    const bool byte = std::string(a[1]) == "touching";
    s << "  <Attribute Name=\"" << a[0] << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n    "
      << data_item(B, byte ? "UChar" : "Float", byte ? 1 : 8, h5_file, bonds_group + "/" + a[1])
      << "\n  </Attribute>\n";
  }
  s << "  <Attribute Name=\"F_s_N\" AttributeType=\"Vector\" Center=\"Cell\">\n    "
    << data_item(B + " 3", "Float", 8, h5_file, bonds_group + "/F_s_N") << "\n  </Attribute>\n"
    << "</Grid>\n";
  return s.str();
}

std::string xdmf_particle_state_attributes(const std::string& h5_file,
                                           const std::string& particles_group,
                                           std::size_t particle_count) {
  const std::string N = std::to_string(particle_count);
  std::ostringstream s;
  for (const char* name : {"state", "clump"})
    s << "<Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Node\">\n  "
      << data_item(N, "Int", 4, h5_file, particles_group + "/" + name) << "\n</Attribute>\n";
  return s.str();
}

}  // namespace thixodem::io
