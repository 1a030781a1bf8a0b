#include "io/dem_checkpoint.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <type_traits>

#include "io/atomic_file.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"

namespace thixodem::io {
namespace {
namespace fs = std::filesystem;
using dem::Vec3;

constexpr const char* kFormat = "thixodem DEM checkpoint";

// rows × cols (cols = 1: a 1-D dataset), contiguous and uncompressed: a checkpoint is written
// often and read once, and deflating it cost more than the stepping it protects (settle.toml:
// ~0.3 s per checkpoint deflated against ~0.03 s raw).
template <class T>
void write_array(H5::Group& g, const std::string& name, const T* data, std::size_t rows, std::size_t cols = 1) {
  const hsize_t dims[2] = {rows, cols};
  const int rank = cols == 1 ? 1 : 2;
  H5::DataSpace space(rank, dims);
  H5::DataSet ds = g.createDataSet(name, h5_type<T>(), space);
  if (rows * cols > 0) ds.write(data, h5_type<T>());
}
template <class T>
void write_vector(H5::Group& g, const std::string& name, const std::vector<T>& v) {
  write_array(g, name, v.data(), v.size());
}
void write_vec3s(H5::Group& g, const std::string& name, const std::vector<Vec3>& v) {
  std::vector<double> flat(3 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int d = 0; d < 3; ++d) flat[3 * i + static_cast<std::size_t>(d)] = v[i][d];
  write_array(g, name, flat.data(), v.size(), 3);
}
void write_vec3(H5::Group& g, const std::string& name, const Vec3& v) {
  write_array(g, name, v.data(), 3);
}
void write_u64_attribute(H5::H5Object& o, const std::string& name, std::uint64_t value) {
  H5::DataSpace scalar(H5S_SCALAR);
  o.createAttribute(name, H5::PredType::NATIVE_UINT64, scalar).write(H5::PredType::NATIVE_UINT64, &value);
}
void write_params(H5::Group& g, const std::string& name, const dem::ContactParams& p) {
  const std::vector<double> v = {p.k_n, p.k_s, p.C_n, p.C_s, p.friction};
  write_vector(g, name, v);
}

// ---- reading, with the file and the item in every error ----------------------------------

class Reader {
 public:
  explicit Reader(const fs::path& file) : file_(file.string()) {}

  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(file_, std::nullopt, "checkpoint", problem);
  }
  H5::Group group(const H5::Group& parent, const std::string& path, const std::string& name) const {
    if (!parent.nameExists(name)) fail(path + "/" + name + " is missing");
    return parent.openGroup(name);
  }
  // A dataset of `cols` columns (1 = 1-D) whose element type is T's class and size; `rows`
  // checked when given.
  template <class T>
  std::vector<T> array(const H5::Group& g, const std::string& path, const std::string& name,
                       std::size_t cols = 1, std::optional<std::size_t> rows = std::nullopt) const {
    const std::string item = path + "/" + name;
    if (!g.nameExists(name)) fail(item + " is missing");
    H5::DataSet ds = g.openDataSet(name);
    const H5T_class_t cls = ds.getTypeClass();
    const bool want_float = std::is_floating_point_v<T>;
    if ((want_float && cls != H5T_FLOAT) || (!want_float && cls != H5T_INTEGER) ||
        ds.getDataType().getSize() != sizeof(T))
      fail(item + " has the wrong element type (expected " + (want_float ? "float" : "integer") + " of " +
           std::to_string(sizeof(T)) + " bytes)");
    H5::DataSpace space = ds.getSpace();
    const int rank = space.getSimpleExtentNdims();
    hsize_t dims[2] = {0, 0};
    if (rank < 1 || rank > 2) fail(item + " has rank " + std::to_string(rank));
    space.getSimpleExtentDims(dims);
    const std::size_t r = dims[0];
    const std::size_t c = rank == 2 ? dims[1] : 1;
    if (c != cols) fail(item + " has " + std::to_string(c) + " columns, expected " + std::to_string(cols));
    if (rows && r != *rows)
      fail(item + " has " + std::to_string(r) + " rows, expected " + std::to_string(*rows));
    std::vector<T> v(r * c);
    if (!v.empty()) ds.read(v.data(), h5_type<T>());
    return v;
  }
  std::vector<Vec3> vec3s(const H5::Group& g, const std::string& path, const std::string& name,
                          std::optional<std::size_t> rows = std::nullopt) const {
    const std::vector<double> flat = array<double>(g, path, name, 3, rows);
    std::vector<Vec3> v(flat.size() / 3);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = Vec3(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
    return v;
  }
  Vec3 vec3(const H5::Group& g, const std::string& path, const std::string& name) const {
    const std::vector<double> v = array<double>(g, path, name, 1, 3);
    return Vec3(v[0], v[1], v[2]);
  }
  dem::ContactParams params(const H5::Group& g, const std::string& path, const std::string& name) const {
    const std::vector<double> v = array<double>(g, path, name, 1, 5);
    dem::ContactParams p;
    p.k_n = v[0];
    p.k_s = v[1];
    p.C_n = v[2];
    p.C_s = v[3];
    p.friction = v[4];
    return p;
  }
  void need_attribute(const H5::H5Object& o, const std::string& path, const std::string& name) const {
    if (!o.attrExists(name)) fail("attribute '" + name + "' of " + path + " is missing");
  }
  double f64(const H5::H5Object& o, const std::string& path, const std::string& name) const {
    return scalar<double>(o, path, name, H5T_FLOAT, "a number");
  }
  std::uint64_t u64(const H5::H5Object& o, const std::string& path, const std::string& name) const {
    return scalar<std::uint64_t>(o, path, name, H5T_INTEGER, "an integer");
  }
  std::string text(const H5::H5Object& o, const std::string& path, const std::string& name) const {
    need_attribute(o, path, name);
    H5::Attribute a = o.openAttribute(name);
    if (a.getTypeClass() != H5T_STRING) fail("attribute '" + name + "' of " + path + " is not text");
    std::string s;
    a.read(a.getStrType(), s);
    while (!s.empty() && s.back() == '\0') s.pop_back();  // write_attribute stores "" as one NUL
    return s;
  }

 private:
  // one scalar attribute of the given class, read as T (h5_type<T>: io/hdf5_writer.hpp)
  template <class T>
  T scalar(const H5::H5Object& o, const std::string& path, const std::string& name,
           H5T_class_t type_class, const char* what) const {
    need_attribute(o, path, name);
    H5::Attribute a = o.openAttribute(name);
    if (a.getTypeClass() != type_class)
      fail("attribute '" + name + "' of " + path + " is not " + what);
    T x{};
    a.read(h5_type<T>(), &x);
    return x;
  }
  std::string file_;
};

std::string snapshot_name(std::size_t k) {
  char b[32];
  std::snprintf(b, sizeof b, "%06zu", k);
  return b;
}

// ---- the world -----------------------------------------------------------------------------

void write_world(H5::H5File& f, const dem::WorldCheckpoint& c) {
  H5::Group w = f.createGroup("/world");
  write_u64_attribute(w, "step", c.step);
  write_attribute(w, "t_s", c.t_s);
  write_u64_attribute(w, "last_reorder_step", c.last_reorder_step);
  write_u64_attribute(w, "rebuilds", c.rebuilds);
  write_u64_attribute(w, "reorders", c.reorders);
  write_u64_attribute(w, "rebuild_requested", c.rebuild_requested ? 1 : 0);
  write_u64_attribute(w, "threads", static_cast<std::uint64_t>(c.threads));
  write_attribute(w, "skin_m", c.skin_m);
  write_attribute(w, "grid_cell_m", c.grid_cell_m);
  write_attribute(w, "dt_s", c.time_step.dt_s);
  write_attribute(w, "dt_crit_s", c.time_step.dt_crit_s);
  write_attribute(w, "dt_ratio", c.time_step.ratio);
  write_u64_attribute(w, "dt_automatic", c.time_step.automatic ? 1 : 0);
  write_attribute(w, "dt_limited_by", c.time_step.limited_by);
  write_vec3(w, "grid_lo_m", c.grid_lo);
  write_vec3(w, "grid_hi_m", c.grid_hi);
  write_params(w, "particle_particle_law", c.particle_particle);
  write_params(w, "particle_wall_law", c.particle_wall);
  write_vector(w, "pass_begin", c.pass_begin);

  const dem::Particles& p = c.particles;
  H5::Group g = w.createGroup("particles");
  write_vec3s(g, "x_m", p.x);
  write_vec3s(g, "v_m_s", p.v);
  write_vec3s(g, "omega_rad_s", p.omega);
  write_vec3s(g, "force_N", p.force);
  write_vec3s(g, "torque_Nm", p.torque);
  write_vector(g, "radius_m", p.radius);
  write_vector(g, "density_kg_m3", p.density);
  write_vector(g, "mass_kg", p.mass);
  write_vector(g, "inv_mass_per_kg", p.inv_mass);
  write_vector(g, "inv_inertia_per_kg_m2", p.inv_inertia);
  write_vector(g, "id", p.id);
  write_vector(g, "class_id", p.class_id);
  write_vector(g, "clump", p.clump);
  write_vec3s(g, "x_at_build_m", c.x_at_build);
  write_vector(g, "index_of_id", c.index_of_id);

  H5::Group l = w.createGroup("pairs");
  const dem::PairList& pl = c.pairs;
  write_vector(l, "offset", pl.offset);
  write_vector(l, "j", pl.j);
  std::vector<std::uint8_t> state(pl.state.size());
  for (std::size_t e = 0; e < state.size(); ++e) state[e] = static_cast<std::uint8_t>(pl.state[e]);
  write_vector(l, "state", state);
  write_vector(l, "touching", pl.touching);
  write_vec3s(l, "xi_m", pl.xi);
  write_vector(l, "law_slot", pl.law_slot);
  write_vector(l, "sqrt_m_eff", pl.sqrt_m_eff);
  write_u64_attribute(l, "max_per_particle", pl.max_per_particle);
  write_u64_attribute(l, "special", pl.special);

  H5::Group wl = w.createGroup("wall_contacts");
  write_vector(wl, "offset", c.wall_contacts.offset);
  write_vector(wl, "element", c.wall_contacts.element);
  write_vector(wl, "touching", c.wall_contacts.touching);
  write_vec3s(wl, "xi_m", c.wall_contacts.xi);

  H5::Group ws = w.createGroup("walls");
  write_u64_attribute(ws, "count", c.walls.size());
  for (std::size_t k = 0; k < c.walls.size(); ++k) {
    const dem::WallSetCheckpoint& s = c.walls[k];
    H5::Group sg = ws.createGroup(snapshot_name(k));
    write_attribute(sg, "name", s.name);
    write_u64_attribute(sg, "elements", s.elements);
    write_params(sg, "law", s.params);
    write_vec3(sg, "offset_m", s.offset);
    write_attribute(sg, "angle_rad", s.angle);
    write_array(sg, "R", s.R.data(), 9);  // column-major, as Eigen stores it
    write_vec3(sg, "velocity_m_s", s.velocity);
    write_attribute(sg, "omega_rad_s", s.omega);
    write_vec3(sg, "omega_vec_rad_s", s.omega_vec);
    write_u64_attribute(sg, "omega_override", s.omega_override ? 1 : 0);
    write_attribute(sg, "omega_override_value", s.omega_override_value);
    write_u64_attribute(sg, "velocity_override", s.velocity_override ? 1 : 0);
    write_vec3(sg, "velocity_override_value", s.velocity_override_value);
    write_vec3(sg, "offset_at_build_m", s.offset_at_build);
    write_attribute(sg, "angle_at_build_rad", s.angle_at_build);
    write_vec3(sg, "force_N", s.force);
    write_vec3(sg, "torque_Nm", s.torque);
    write_attribute(sg, "power_W", s.power);
    write_attribute(sg, "work_J", s.work);
    write_u64_attribute(sg, "contacts", s.contacts);
  }
}

dem::WorldCheckpoint read_world(const Reader& rd, const H5::H5File& f) {
  dem::WorldCheckpoint c;
  const H5::Group root = f.openGroup("/");
  const H5::Group w = rd.group(root, "", "world");
  const std::string W = "/world";
  c.step = rd.u64(w, W, "step");
  c.t_s = rd.f64(w, W, "t_s");
  c.last_reorder_step = rd.u64(w, W, "last_reorder_step");
  c.rebuilds = rd.u64(w, W, "rebuilds");
  c.reorders = rd.u64(w, W, "reorders");
  c.rebuild_requested = rd.u64(w, W, "rebuild_requested") != 0;
  const std::uint64_t threads = rd.u64(w, W, "threads");
  if (threads < 1 || threads > 64) rd.fail("/world threads = " + std::to_string(threads) + " is not in 1..64");
  c.threads = static_cast<int>(threads);
  c.skin_m = rd.f64(w, W, "skin_m");
  c.grid_cell_m = rd.f64(w, W, "grid_cell_m");
  c.time_step.dt_s = rd.f64(w, W, "dt_s");
  c.time_step.dt_crit_s = rd.f64(w, W, "dt_crit_s");
  c.time_step.ratio = rd.f64(w, W, "dt_ratio");
  c.time_step.automatic = rd.u64(w, W, "dt_automatic") != 0;
  c.time_step.limited_by = rd.text(w, W, "dt_limited_by");
  c.grid_lo = rd.vec3(w, W, "grid_lo_m");
  c.grid_hi = rd.vec3(w, W, "grid_hi_m");
  c.particle_particle = rd.params(w, W, "particle_particle_law");
  c.particle_wall = rd.params(w, W, "particle_wall_law");
  c.pass_begin = rd.array<std::uint32_t>(w, W, "pass_begin");

  const std::string P = W + "/particles";
  const H5::Group g = rd.group(w, W, "particles");
  dem::Particles& p = c.particles;
  p.x = rd.vec3s(g, P, "x_m");
  const std::size_t N = p.x.size();
  p.v = rd.vec3s(g, P, "v_m_s", N);
  p.omega = rd.vec3s(g, P, "omega_rad_s", N);
  p.force = rd.vec3s(g, P, "force_N", N);
  p.torque = rd.vec3s(g, P, "torque_Nm", N);
  p.radius = rd.array<double>(g, P, "radius_m", 1, N);
  p.density = rd.array<double>(g, P, "density_kg_m3", 1, N);
  p.mass = rd.array<double>(g, P, "mass_kg", 1, N);
  p.inv_mass = rd.array<double>(g, P, "inv_mass_per_kg", 1, N);
  p.inv_inertia = rd.array<double>(g, P, "inv_inertia_per_kg_m2", 1, N);
  p.id = rd.array<std::uint32_t>(g, P, "id", 1, N);
  p.class_id = rd.array<std::uint8_t>(g, P, "class_id", 1, N);
  p.clump = rd.array<std::int32_t>(g, P, "clump", 1, N);
  c.x_at_build = rd.vec3s(g, P, "x_at_build_m", N);
  c.index_of_id = rd.array<std::uint32_t>(g, P, "index_of_id", 1, N);

  const std::string L = W + "/pairs";
  const H5::Group l = rd.group(w, W, "pairs");
  dem::PairList& pl = c.pairs;
  pl.offset = rd.array<std::uint32_t>(l, L, "offset", 1, N + 1);
  pl.j = rd.array<std::uint32_t>(l, L, "j");
  const std::size_t E = pl.j.size();
  const std::vector<std::uint8_t> state = rd.array<std::uint8_t>(l, L, "state", 1, E);
  pl.state.resize(E);
  for (std::size_t e = 0; e < E; ++e) {
    if (state[e] > static_cast<std::uint8_t>(dem::PairState::same_clump))
      rd.fail(L + "/state[" + std::to_string(e) + "] = " + std::to_string(state[e]) + " is not a pair state");
    pl.state[e] = static_cast<dem::PairState>(state[e]);
  }
  pl.touching = rd.array<std::uint8_t>(l, L, "touching", 1, E);
  pl.xi = rd.vec3s(l, L, "xi_m", E);
  pl.law_slot = rd.array<std::int32_t>(l, L, "law_slot", 1, E);
  pl.sqrt_m_eff = rd.array<double>(l, L, "sqrt_m_eff", 1, E);
  pl.max_per_particle = static_cast<std::uint32_t>(rd.u64(l, L, "max_per_particle"));
  pl.special = static_cast<std::size_t>(rd.u64(l, L, "special"));

  const std::string WL = W + "/wall_contacts";
  const H5::Group wl = rd.group(w, W, "wall_contacts");
  c.wall_contacts.offset = rd.array<std::uint32_t>(wl, WL, "offset", 1, N + 1);
  c.wall_contacts.element = rd.array<std::uint32_t>(wl, WL, "element");
  const std::size_t WE = c.wall_contacts.element.size();
  c.wall_contacts.touching = rd.array<std::uint8_t>(wl, WL, "touching", 1, WE);
  c.wall_contacts.xi = rd.vec3s(wl, WL, "xi_m", WE);

  const std::string WS = W + "/walls";
  const H5::Group ws = rd.group(w, W, "walls");
  const std::uint64_t sets = rd.u64(ws, WS, "count");
  if (sets > 100000) rd.fail(WS + " count = " + std::to_string(sets) + " is not plausible");
  c.walls.resize(static_cast<std::size_t>(sets));
  for (std::size_t k = 0; k < c.walls.size(); ++k) {
    const std::string S = WS + "/" + snapshot_name(k);
    const H5::Group sg = rd.group(ws, WS, snapshot_name(k));
    dem::WallSetCheckpoint& s = c.walls[k];
    s.name = rd.text(sg, S, "name");
    s.elements = static_cast<std::size_t>(rd.u64(sg, S, "elements"));
    s.params = rd.params(sg, S, "law");
    s.offset = rd.vec3(sg, S, "offset_m");
    s.angle = rd.f64(sg, S, "angle_rad");
    const std::vector<double> R = rd.array<double>(sg, S, "R", 1, 9);
    std::copy(R.begin(), R.end(), s.R.data());
    s.velocity = rd.vec3(sg, S, "velocity_m_s");
    s.omega = rd.f64(sg, S, "omega_rad_s");
    s.omega_vec = rd.vec3(sg, S, "omega_vec_rad_s");
    s.omega_override = rd.u64(sg, S, "omega_override") != 0;
    s.omega_override_value = rd.f64(sg, S, "omega_override_value");
    s.velocity_override = rd.u64(sg, S, "velocity_override") != 0;
    s.velocity_override_value = rd.vec3(sg, S, "velocity_override_value");
    s.offset_at_build = rd.vec3(sg, S, "offset_at_build_m");
    s.angle_at_build = rd.f64(sg, S, "angle_at_build_rad");
    s.force = rd.vec3(sg, S, "force_N");
    s.torque = rd.vec3(sg, S, "torque_Nm");
    s.power = rd.f64(sg, S, "power_W");
    s.work = rd.f64(sg, S, "work_J");
    s.contacts = static_cast<std::uint32_t>(rd.u64(sg, S, "contacts"));
  }
  return c;
}

// ---- the run history -----------------------------------------------------------------------

void write_history(H5::H5File& f, const DemRunHistory& h) {
  H5::Group run = f.createGroup("/run");
  H5::Group ts = run.createGroup("timeseries");
  std::string names;
  for (const auto& n : h.rows.names) names += n + "\n";
  write_attribute(ts, "columns", names);
  write_u64_attribute(ts, "rows", h.rows.rows());
  write_table(ts, h.rows);
  H5::Group sn = run.createGroup("snapshots");
  write_u64_attribute(sn, "count", h.snapshots.size());
  for (std::size_t k = 0; k < h.snapshots.size(); ++k) {
    const DemSnapshotState& s = h.snapshots[k];
    H5::Group g = sn.createGroup(snapshot_name(k));
    write_attribute(g, "t_s", s.t_s);
    write_u64_attribute(g, "step", s.step);
    write_vec3s(g, "x_m", s.x);
    write_vec3s(g, "v_m_s", s.v);
    write_vec3s(g, "omega_rad_s", s.omega);
    write_vector(g, "class_id", s.class_id);
    write_vector(g, "clump", s.clump);
    write_vec3s(g, "wall_offset_m", s.wall_offset);
    write_vector(g, "wall_angle_rad", s.wall_angle);
    std::vector<double> R(9 * s.wall_R.size());
    for (std::size_t w = 0; w < s.wall_R.size(); ++w) std::copy(s.wall_R[w].data(), s.wall_R[w].data() + 9, R.begin() + 9 * static_cast<std::ptrdiff_t>(w));
    write_array(g, "wall_R", R.data(), s.wall_R.size(), 9);
  }
}

DemRunHistory read_history(const Reader& rd, const H5::H5File& f, std::size_t particles, std::size_t walls) {
  DemRunHistory h;
  const H5::Group root = f.openGroup("/");
  const H5::Group run = rd.group(root, "", "run");
  const H5::Group ts = rd.group(run, "/run", "timeseries");
  const std::string T = "/run/timeseries";
  const std::string names = rd.text(ts, T, "columns");
  const std::uint64_t rows = rd.u64(ts, T, "rows");
  std::size_t from = 0;
  while (from < names.size()) {
    const std::size_t nl = names.find('\n', from);
    const std::string name = names.substr(from, nl == std::string::npos ? std::string::npos : nl - from);
    if (!name.empty()) h.rows.add_column(name, rd.array<double>(ts, T, name, 1, static_cast<std::size_t>(rows)));
    if (nl == std::string::npos) break;
    from = nl + 1;
  }
  const H5::Group sn = rd.group(run, "/run", "snapshots");
  const std::string S = "/run/snapshots";
  const std::uint64_t count = rd.u64(sn, S, "count");
  if (count > 10000000) rd.fail(S + " count = " + std::to_string(count) + " is not plausible");
  h.snapshots.resize(static_cast<std::size_t>(count));
  for (std::size_t k = 0; k < h.snapshots.size(); ++k) {
    const std::string G = S + "/" + snapshot_name(k);
    const H5::Group g = rd.group(sn, S, snapshot_name(k));
    DemSnapshotState& s = h.snapshots[k];
    s.t_s = rd.f64(g, G, "t_s");
    s.step = rd.u64(g, G, "step");
    s.x = rd.vec3s(g, G, "x_m", particles);
    s.v = rd.vec3s(g, G, "v_m_s", particles);
    s.omega = rd.vec3s(g, G, "omega_rad_s", particles);
    s.class_id = rd.array<std::uint8_t>(g, G, "class_id", 1, particles);
    s.clump = rd.array<std::int32_t>(g, G, "clump", 1, particles);
    s.wall_offset = rd.vec3s(g, G, "wall_offset_m", walls);
    s.wall_angle = rd.array<double>(g, G, "wall_angle_rad", 1, walls);
    const std::vector<double> R = rd.array<double>(g, G, "wall_R", 9, walls);
    s.wall_R.resize(walls);
    for (std::size_t w = 0; w < walls; ++w) std::copy(R.begin() + 9 * static_cast<std::ptrdiff_t>(w), R.begin() + 9 * static_cast<std::ptrdiff_t>(w + 1), s.wall_R[w].data());
  }
  return h;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

DemSnapshotState capture_snapshot_state(const dem::World& world) {
  DemSnapshotState s;
  const dem::Particles& p = world.particles();
  const std::size_t n = p.size();
  s.t_s = world.time_s();
  s.step = world.step_count();
  s.x.resize(n);
  s.v.resize(n);
  s.omega.resize(n);
  s.class_id.resize(n);
  s.clump.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t id = p.id[i];
    s.x[id] = p.x[i];
    s.v[id] = p.v[i];
    s.omega[id] = p.omega[i];
    s.class_id[id] = p.class_id[i];
    s.clump[id] = p.clump[i];
  }
  for (std::size_t k = 0; k < world.wall_set_count(); ++k) {
    const dem::WallSetState& w = world.wall_state(k);
    s.wall_offset.push_back(w.offset);
    s.wall_angle.push_back(w.angle);
    s.wall_R.push_back(w.R);
  }
  return s;
}

void write_dem_checkpoint(const fs::path& file, const dem::World& world, const DemCheckpointMeta& meta,
                          const DemRunHistory& history, const dem::BondNetwork* bonds,
                          const dem::ClumpSystem* clumps) {
  const dem::WorldCheckpoint c = world.checkpoint();
  write_atomically(file, [&](const fs::path& tmp) {
    try {
      H5::Exception::dontPrint();
      H5::H5File f(tmp.string(), H5F_ACC_TRUNC);
      write_provenance(f, meta.scene_text);
      write_attribute(f, "format", std::string(kFormat));
      write_u64_attribute(f, "format_version", static_cast<std::uint64_t>(dem_checkpoint_format_version));
      write_attribute(f, "scene_source", meta.scene_source);
      write_attribute(f, "scene_name", meta.scene_name);
      write_u64_attribute(f, "step", c.step);
      write_attribute(f, "time_s", c.t_s);
      write_u64_attribute(f, "particles", c.size());
      write_u64_attribute(f, "threads", static_cast<std::uint64_t>(c.threads));
      write_u64_attribute(f, "record_every", meta.record_every);
      write_u64_attribute(f, "snapshot_every", meta.snapshot_every);
      write_u64_attribute(f, "checkpoint_every", meta.checkpoint_every);
      write_u64_attribute(f, "end_step", meta.end_step);
      write_world(f, c);
      write_history(f, history);
      H5::Group root = f.openGroup("/");
      if (bonds) {
        write_bond_network(root, world, *bonds, ParticleRows::by_index);
        write_break_log(root, *bonds);
      }
      if (clumps) write_clumps(root, world, *clumps);
      f.close();
    } catch (const H5::Exception& e) {
      throw std::runtime_error("HDF5 error writing the checkpoint " + file.string() + ": " + e.getDetailMsg());
    }
  });
}

DemCheckpoint read_dem_checkpoint(const fs::path& file) {
  const Reader rd(file);
  if (!fs::exists(file)) rd.fail("the file does not exist");
  DemCheckpoint c;
  try {
    H5::Exception::dontPrint();
    if (!H5::H5File::isHdf5(file.string())) rd.fail("not an HDF5 file (damaged or not a checkpoint)");
    H5::H5File f(file.string(), H5F_ACC_RDONLY);
    const H5::Group root = f.openGroup("/");
    if (!root.attrExists("format") || rd.text(root, "/", "format") != kFormat)
      rd.fail("not a thixodem DEM checkpoint (root attribute format is not \"" + std::string(kFormat) + "\")");
    const std::uint64_t version = rd.u64(root, "/", "format_version");
    if (version != static_cast<std::uint64_t>(dem_checkpoint_format_version))
      rd.fail("format_version " + std::to_string(version) + " is not the supported " +
              std::to_string(dem_checkpoint_format_version));
    DemCheckpointMeta& m = c.meta;
    m.scene_text = rd.text(root, "/", "scenario");
    m.scene_source = rd.text(root, "/", "scene_source");
    m.scene_name = rd.text(root, "/", "scene_name");
    m.version = rd.text(root, "/", "thixodem_version");
    m.git_hash = rd.text(root, "/", "git_hash");
    m.record_every = rd.u64(root, "/", "record_every");
    m.snapshot_every = rd.u64(root, "/", "snapshot_every");
    m.checkpoint_every = rd.u64(root, "/", "checkpoint_every");
    m.end_step = rd.u64(root, "/", "end_step");
    if (m.record_every == 0 || m.snapshot_every == 0) rd.fail("record_every and snapshot_every must be >= 1");
    c.world = read_world(rd, f);
    if (rd.u64(root, "/", "step") != c.world.step)
      rd.fail("the root attribute step disagrees with /world step");
    c.history = read_history(rd, f, c.world.size(), c.world.walls.size());
    try {
      c.extensions = read_bonds_clumps(root);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      rd.fail(std::string("bonds/clumps: ") + e.what());
    }
    f.close();
  } catch (const H5::Exception& e) {
    rd.fail("HDF5 error while reading (" + e.getDetailMsg() + "): damaged file?");
  }
  return c;
}

void resume_dem_output(dem::World& world, DemOutput& output, const DemCheckpoint& c, const fs::path& file) {
  const std::string source = file.string();
  try {
    // the earlier snapshots: the world in each snapshot's state (lists as in the checkpoint:
    // a snapshot reads positions, velocities, classes, clumps and the wall poses only)
    dem::WorldCheckpoint at = c.world;
    for (const DemSnapshotState& s : c.history.snapshots) {
      for (std::uint32_t id = 0; id < at.size(); ++id) {
        const std::size_t i = at.index_of_id[id];
        at.particles.x[i] = s.x[id];
        at.particles.v[i] = s.v[id];
        at.particles.omega[i] = s.omega[id];
        at.particles.class_id[i] = s.class_id[id];
        at.particles.clump[i] = s.clump[id];
      }
      for (std::size_t k = 0; k < at.walls.size(); ++k) {
        at.walls[k].offset = s.wall_offset[k];
        at.walls[k].angle = s.wall_angle[k];
        at.walls[k].R = s.wall_R[k];
      }
      at.t_s = s.t_s;
      at.step = s.step;
      world.restore(at);
      output.snapshot(world);
    }
    world.restore(c.world);
  } catch (const dem::SetupError& e) {
    throw InputError(source, std::nullopt, "checkpoint", e.what());
  }
  // the earlier rows
  try {
    output.resume_rows(c.history.rows);
  } catch (const std::invalid_argument&) {
    throw InputError(source, std::nullopt, "checkpoint",
                     "its time-series columns are not those of this scene's world (other walls?)");
  }
}

// ---------------------------------------------------------------------------------------------

DemCheckpointRunResult run_dem_with_checkpoints(dem::World& world, DemOutput& out, const DemRunPlan& plan,
                                                DemCheckpointPlan& ck, const DemRunCallbacks& cb) {
  using clock = std::chrono::steady_clock;
  DemCheckpointRunResult result;
  DemRunResult& res = result.run;
  const std::uint64_t start = world.step_count();
  const std::uint64_t end = start + plan.steps;
  const std::uint64_t rec_every = std::max<std::uint64_t>(1, plan.record_every);
  const std::uint64_t snap_every =
      std::max<std::uint64_t>(1, plan.snapshot_every == 0 ? std::max<std::uint64_t>(1, end) : plan.snapshot_every);
  const std::uint64_t ck_every = ck.every_steps;
  const std::uint64_t never = static_cast<std::uint64_t>(-1);
  // without a checkpoint file (run_dem) nothing is written and no history is kept
  const bool checkpoints = !ck.file.empty();
  DemRunHistory& history = ck.history;
  if (checkpoints && history.rows.names.empty())
    for (const auto& name : dem_timeseries_columns(world)) history.rows.add_column(name, {});
  auto keep_last_row = [&] {
    if (!checkpoints) return;
    const Table& t = out.timeseries();
    for (std::size_t c = 0; c < t.columns.size(); ++c) history.rows.columns[c].push_back(t.columns[c].back());
  };
  auto last_checkpoint_wall = clock::now();
  auto keep_snapshot = [&] {
    if (checkpoints) history.snapshots.push_back(capture_snapshot_state(world));
  };
  auto checkpoint = [&] {
    if (!checkpoints) return;
    write_dem_checkpoint(ck.file, world, ck.meta, history, ck.bonds, ck.clumps);
    last_checkpoint_wall = clock::now();
    ++result.checkpoints_written;
    result.last_checkpoint_step = world.step_count();
    result.has_checkpoint = true;
  };
  // the first state of a fresh run; a resumed output already holds the rows and snapshots up
  // to the checkpoint
  if (!ck.resumed) {
    out.record(world);
    if (start % rec_every == 0) keep_last_row();
    out.snapshot(world);
    if (start % snap_every == 0) keep_snapshot();
  }
  // a resumed history holds the row / snapshot of the checkpoint's step when it is periodic
  const std::uint64_t last_rec_init = !ck.resumed || start % rec_every == 0 ? start : never;
  const std::uint64_t last_snap_init = !ck.resumed || start % snap_every == 0 ? start : never;
  std::uint64_t last_rec = last_rec_init, last_snap = last_snap_init;
  std::uint64_t next_rec = (start / rec_every + 1) * rec_every;
  std::uint64_t next_snap = (start / snap_every + 1) * snap_every;
  std::uint64_t next_ck = ck_every > 0 ? (start / ck_every + 1) * ck_every : never;
  double stepping_s = 0.0, last_report = 0.0;
  std::uint64_t chunk_limit = 16;
  const double dt = world.dt_s();
  try {
    while (world.step_count() < end) {
      const std::uint64_t now = world.step_count();
      std::uint64_t target = std::min({next_rec, next_snap, next_ck, end});
      if (cb.progress || ck.stop_requested) target = std::min(target, now + chunk_limit);
      const auto t0 = clock::now();
      if (cb.before_step) {
        while (world.step_count() < target) {
          cb.before_step(world);
          world.step();
        }
      } else {
        world.advance(target - now);
      }
      stepping_s += std::chrono::duration<double>(clock::now() - t0).count();
      const std::uint64_t done = world.step_count();
      if (done >= next_rec) {
        out.record(world);
        keep_last_row();
        last_rec = done;
        next_rec += rec_every;
      }
      if (done >= next_snap) {
        out.snapshot(world);
        keep_snapshot();
        last_snap = done;
        next_snap += snap_every;
      }
      if (done >= next_ck) {
        const double since = std::chrono::duration<double>(clock::now() - last_checkpoint_wall).count();
        if (since >= ck.min_wall_s_between) checkpoint();
        next_ck += ck_every;
      }
      if (cb.progress || ck.stop_requested) {  // chunks of ~¼ of the progress interval
        const double rate = static_cast<double>(done - start) / std::max(stepping_s, 1e-9);
        chunk_limit = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(0.25 * cb.progress_interval_s * rate));
      }
      if (ck.stop_requested && *ck.stop_requested != 0) {
        if (result.last_checkpoint_step != done || !result.has_checkpoint) checkpoint();
        result.interrupted = true;
        res.steps_done = done - start;
        res.wall_s = stepping_s;
        return result;
      }
      if (cb.progress) {
        const double rate = static_cast<double>(done - start) / std::max(stepping_s, 1e-9);
        if (stepping_s - last_report >= cb.progress_interval_s || done == end) {
          last_report = stepping_s;
          DemRunProgress pr;
          pr.steps_done = done - start;
          pr.steps_total = plan.steps;
          pr.t_s = world.time_s();
          pr.t_end_s = world.time_s() + static_cast<double>(end - done) * dt;
          pr.wall_s = stepping_s;
          pr.steps_per_s = rate;
          pr.eta_s = static_cast<double>(end - done) / std::max(rate, 1e-9);
          cb.progress(pr);
        }
      }
    }
    // the last state (a row and a snapshot of their own when off the periodic schedule: the
    // history keeps only periodic ones, which a continuation will not write again)
    const std::uint64_t done = world.step_count();
    if (last_rec != done) out.record(world);
    if (last_snap != done) out.snapshot(world);
    if (result.last_checkpoint_step != done || !result.has_checkpoint) checkpoint();
    res.files = out.finish(world);
  } catch (const dem::SimulationError& e) {
    res.faulted = true;
    res.fault_message = e.what();
    res.fault_step = e.step();
    res.fault_particle_id = e.particle_id();
    res.files = out.finish_faulted(world, e);
  }
  res.steps_done = world.step_count() - start;
  res.wall_s = stepping_s;
  return result;
}

DemRunResult run_dem(dem::World& world, DemOutput& out, const DemRunPlan& plan,
                     const DemRunCallbacks& cb) {
  DemCheckpointPlan none;  // no file: no checkpoint, no history
  return run_dem_with_checkpoints(world, out, plan, none, cb).run;
}

}  // namespace thixodem::io
