#include "io/dem_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <unistd.h>

#include "io/hdf5_writer.hpp"
#include "io/sealed_file.hpp"
#include "io/input_error.hpp"

namespace thixodem::io {
namespace {
namespace fs = std::filesystem;
using dem::Vec3;

std::string sanitize(const std::string& name) { return hdf5_safe_name(name); }

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

void write_int_attribute(H5::H5Object& o, const std::string& name, long long value) {
  H5::DataSpace scalar(H5S_SCALAR);
  H5::Attribute a = o.createAttribute(name, H5::PredType::NATIVE_LLONG, scalar);
  a.write(H5::PredType::NATIVE_LLONG, &value);
}

constexpr const char* kLockName = ".dem.lock";
constexpr const char* kPartFormat = "thixodem DEM output part";

std::string numbered(std::size_t k) {
  char b[32];
  std::snprintf(b, sizeof b, "%06zu", k);
  return b;
}

void write_u64_attribute(H5::H5Object& o, const std::string& name, std::uint64_t value) {
  H5::DataSpace scalar(H5S_SCALAR);
  o.createAttribute(name, H5::PredType::NATIVE_UINT64, scalar).write(H5::PredType::NATIVE_UINT64, &value);
}

// The HDF5 C++ API throws H5::Exception, which is not a std::exception: convert.
template <class F>
void h5_guard(const std::string& what, F&& f) {
  try {
    f();
  } catch (const H5::Exception& e) {
    throw std::runtime_error("HDF5 error (" + what + "): " + e.getDetailMsg());
  }
}

void push(std::vector<double>& out, const Vec3& v) {
  out.push_back(v.x());
  out.push_back(v.y());
  out.push_back(v.z());
}

// Unit vectors e1, e2 completing `axis` to a right-handed frame.
void frame(const Vec3& axis, Vec3& e1, Vec3& e2) {
  const Vec3 t = std::abs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  e1 = (t - t.dot(axis) * axis).normalized();
  e2 = axis.cross(e1);
}

// The walls as triangles for viewing: planes as a square patch over the cell-grid box,
// profile segments revolved in 48 sectors (turned by the set's angle), facets as they are.
struct WallMesh {
  std::vector<double> vertices;  // V×3, m
  std::vector<int> triangles;    // T×3
  std::vector<int> set;          // T
  void triangle(const Vec3& a, const Vec3& b, const Vec3& c, std::uint32_t s) {
    const int v0 = static_cast<int>(vertices.size() / 3);
    push(vertices, a);
    push(vertices, b);
    push(vertices, c);
    triangles.insert(triangles.end(), {v0, v0 + 1, v0 + 2});
    set.push_back(static_cast<int>(s));
  }
};

WallMesh wall_mesh(const dem::World& w) {
  WallMesh m;
  const Vec3 lo = w.grid().lo, hi = w.grid().hi;
  const Vec3 centre = 0.5 * (lo + hi);
  const double half = 0.5 * (hi - lo).maxCoeff();
  constexpr int sectors = 48;
  for (const auto& e : w.wall_elements()) {
    switch (e.kind) {
      case dem::WallElementKind::plane: {
        const Vec3 n = e.b;
        Vec3 e1, e2;
        frame(n, e1, e2);
        const Vec3 c = centre - (centre - e.a).dot(n) * n;
        const Vec3 p00 = c - half * e1 - half * e2, p10 = c + half * e1 - half * e2;
        const Vec3 p11 = c + half * e1 + half * e2, p01 = c - half * e1 + half * e2;
        m.triangle(p00, p10, p11, e.set);
        m.triangle(p00, p11, p01, e.set);
        break;
      }
      case dem::WallElementKind::profile_segment: {
        const auto& s = w.wall_state(e.set);
        Vec3 e1, e2;
        frame(s.profile_axis, e1, e2);
        auto at = [&](double rho, double z, int k) {
          const double phi = 2.0 * std::numbers::pi * k / sectors + s.angle;
          return Vec3(s.profile_origin + z * s.profile_axis +
                      rho * (std::cos(phi) * e1 + std::sin(phi) * e2));
        };
        const auto& g = e.segment;
        for (int k = 0; k < sectors; ++k) {
          const Vec3 a = at(g.rho0, g.z0, k), b = at(g.rho0, g.z0, k + 1);
          const Vec3 c = at(g.rho1, g.z1, k + 1), d = at(g.rho1, g.z1, k);
          if (g.rho0 > 0.0) m.triangle(a, b, c, e.set);  // degenerate at the axis otherwise
          if (g.rho1 > 0.0) m.triangle(a, c, d, e.set);
        }
        break;
      }
      case dem::WallElementKind::triangle:
        m.triangle(e.a, e.b, e.c, e.set);
        break;
    }
  }
  return m;
}

std::string data_item(const std::string& dims, const char* type, int precision,
                      const std::string& h5, const std::string& path) {
  return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" +
         std::to_string(precision) + "\" Format=\"HDF\">" + h5 + ":" + path + "</DataItem>";
}

}  // namespace

// ---------------------------------------------------------------------------------------------

DemOutputFiles dem_output_files(const fs::path& dir) {
  return {dir / "dem.h5", dir / "dem.xdmf", dir / "dem_timeseries.csv", dir / "dem_parts"};
}

std::vector<std::string> dem_timeseries_columns(const dem::World& w) {
  std::vector<std::string> c = {"t_s",
                                "step",
                                "E_kin_translational_J",
                                "E_kin_rotational_J",
                                "E_gravitational_J",
                                "E_elastic_J",
                                "E_total_J",
                                "wall_work_J",
                                "E_total_minus_wall_work_J",
                                "contacts_particle_particle",
                                "contacts_particle_wall",
                                "max_overlap_ratio",
                                "z_top_m",
                                "rebuilds"};
  for (std::size_t k = 0; k < w.wall_set_count(); ++k) {
    const std::string n = sanitize(w.wall_set(k).name);
    for (const char* s : {"_F_x_N", "_F_y_N", "_F_z_N", "_T_x_Nm", "_T_y_Nm", "_T_z_Nm",
                          "_T_axis_Nm", "_omega_rad_s", "_contacts", "_work_J"})
      c.push_back(n + s);
  }
  return c;
}

std::vector<double> dem_timeseries_row(const dem::World& w) {
  const dem::EnergyReport e = w.energies();
  const dem::ContactStats st = w.contact_stats();
  double z_top = -std::numeric_limits<double>::infinity();
  for (const Vec3& x : w.particles().x) z_top = std::max(z_top, x.z());
  const double total = e.total();
  std::vector<double> r = {w.time_s(),
                           static_cast<double>(w.step_count()),
                           e.kinetic_translational,
                           e.kinetic_rotational,
                           e.gravitational,
                           e.elastic,
                           total,
                           w.wall_work(),
                           total - w.wall_work(),
                           static_cast<double>(st.particle_particle),
                           static_cast<double>(st.particle_wall),
                           st.max_overlap_ratio,
                           z_top,
                           static_cast<double>(w.rebuild_count())};
  for (std::size_t k = 0; k < w.wall_set_count(); ++k) {
    const dem::WallSetState& s = w.wall_state(k);
    r.insert(r.end(), {s.force.x(), s.force.y(), s.force.z(), s.torque.x(), s.torque.y(),
                       s.torque.z(), s.torque.dot(s.axis), s.omega, static_cast<double>(s.contacts),
                       s.work});
  }
  return r;
}


// ---- the output ------------------------------------------------------------------------------

namespace {

bool valid_series_name(const std::string& n) {
  if (n.empty()) return false;
  for (char c : n)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

std::uint64_t new_run_id() {
  std::random_device rd;
  std::uint64_t id = 0;
  while (id == 0) id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return id;
}

void append_text(const fs::path& p, const std::string& text) { append_file_checked(p, text); }

std::string run_prefix(std::uint64_t run_id) {
  char b[24];
  std::snprintf(b, sizeof b, "%016llx-", static_cast<unsigned long long>(run_id));
  return b;
}

// The file an external link points to ("" when `name` is not an external link).
std::string external_link_file(const H5::Group& g, const std::string& name) {
  H5L_info_t info;
  if (H5Lget_info(g.getId(), name.c_str(), &info, H5P_DEFAULT) < 0 || info.type != H5L_TYPE_EXTERNAL) return "";
  std::vector<char> buf(info.u.val_size);
  if (H5Lget_val(g.getId(), name.c_str(), buf.data(), buf.size(), H5P_DEFAULT) < 0) return "";
  const char* file = nullptr;
  const char* object = nullptr;
  unsigned flags = 0;
  if (H5Lunpack_elink_val(buf.data(), buf.size(), &flags, &file, &object) < 0 || !file) return "";
  return file;
}

// The source files of a virtual dataset (empty for an ordinary one).
std::vector<std::string> virtual_sources(const H5::DataSet& ds) {
  std::vector<std::string> files;
  const H5::DSetCreatPropList p = ds.getCreatePlist();
  if (H5Pget_layout(p.getId()) != H5D_VIRTUAL) return files;
  size_t count = 0;
  H5Pget_virtual_count(p.getId(), &count);
  for (size_t k = 0; k < count; ++k) {
    const ssize_t n = H5Pget_virtual_filename(p.getId(), k, nullptr, 0);
    std::string name(static_cast<std::size_t>(std::max<ssize_t>(n, 0)) + 1, '\0');
    H5Pget_virtual_filename(p.getId(), k, name.data(), name.size());
    name.resize(static_cast<std::size_t>(std::max<ssize_t>(n, 0)));
    files.push_back(name);
  }
  return files;
}

}  // namespace

std::string DemOutput::file_name(const char* kind, std::size_t k) const {
  return run_prefix(run_id_) + kind + numbered(k) + ".h5";
}

void DemOutput::init_series(const dem::World& world) {
  state_.push_back({"timeseries", files_.csv});
  Table dem_rows;
  for (const auto& name : dem_timeseries_columns(world)) dem_rows.add_column(name, {});
  series_.push_back(std::move(dem_rows));
  std::set<std::string> taken = {"timeseries", "snapshots", "walls", "scenario", "part", "dem_timeseries", "dem"};
  for (const DemSeriesSpec& s : info_.extra_series) {
    if (!valid_series_name(s.name) || !taken.insert(s.name).second)
      throw std::invalid_argument("DemOutput: series name '" + s.name + "' is not a free [A-Za-z0-9_] name");
    if (s.columns.empty()) throw std::invalid_argument("DemOutput: series '" + s.name + "' has no columns");
    state_.push_back({s.name, dir_ / (s.name + ".csv")});
    Table t;
    for (const auto& c : s.columns) t.add_column(c, {});
    series_.push_back(std::move(t));
  }
  // temporaries of a killed run (we hold the lock: no live run writes here)
  remove_stale_temporaries(files_.h5);
  remove_stale_temporaries(files_.xdmf);
  for (const SeriesState& s : state_) remove_stale_temporaries(s.csv);
  std::error_code ec;
  if (fs::is_directory(files_.parts, ec))
    for (const auto& e : fs::directory_iterator(files_.parts, ec)) {
      const std::string n = e.path().filename().string();
      if (!n.empty() && n.front() == '.' && n.find(".tmp.") != std::string::npos) fs::remove(e.path(), ec);
    }
}

DemOutput::DemOutput(const fs::path& dir, const dem::World& world, DemOutputInfo info)
    : dir_(dir), files_(dem_output_files(dir)), info_(std::move(info)) {
  if (!world.initialized()) throw std::logic_error("DemOutput: initialise the world first");
  fs::create_directories(dir);
  lock_ = std::make_unique<DirectoryLock>(dir, kLockName);
  init_series(world);
  run_id_ = new_run_id();
  // the index writer tried at once (the scene text, the wall names): a refusal now, not later
  h5_guard("a trial write of the index dem.h5", [&] {
    H5::Exception::dontPrint();
    H5::H5File f = in_memory_file("trial_dem_index_" + std::to_string(::getpid()) + "_" + run_prefix(run_id_));
    write_index(f, world, "running", nullptr);
    f.close();
  });
}

DemOutput::DemOutput(const fs::path& dir, const dem::World& world, DemOutputInfo info,
                     const DemOutputPosition& at, const fs::path& source_dir)
    : dir_(dir), files_(dem_output_files(dir)), info_(std::move(info)) {
  if (!world.initialized()) throw std::logic_error("DemOutput: initialise the world first");
  fs::create_directories(dir);
  lock_ = std::make_unique<DirectoryLock>(dir, kLockName);
  init_series(world);
  run_id_ = at.run_id;
  replaces_earlier_run_ = false;
  resume_from_index(at, source_dir);
  // rewritten at once, cut back to the checkpoint: one row file with every row, the CSVs, the
  // index and the XDMF; then the files past the checkpoint and those of other runs go
  std::set<std::string> keep;
  for (const SnapshotRecord& r : snapshots_) keep.insert(fs::path(r.file).filename().string());
  for (std::size_t s = 0; s < state_.size(); ++s) state_[s].published = 0;
  publish_with(world, "running", nullptr, true);
  // that file holds the whole past of the run: never merged again (the counter starts above it)
  if (!pieces_.empty()) pieces_.back().level = std::numeric_limits<unsigned>::max();
  for (const RowFile& r : pieces_) keep.insert(fs::path(r.file).filename().string());
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(files_.parts, ec))
    if (!keep.count(e.path().filename().string())) fs::remove(e.path(), ec);
}

void DemOutput::resume_from_index(const DemOutputPosition& at, const fs::path& source_dir) {
  const fs::path index = source_dir / "dem.h5";
  auto refuse = [](const fs::path& file, const std::string& problem) -> InputError {
    return InputError(file.string(), std::nullopt, "checkpoint", problem);
  };
  if (at.series_rows.size() != state_.size())
    throw refuse(source_dir / "checkpoint.h5", "its outputs have " + std::to_string(at.series_rows.size()) +
                                                   " time series, this run " + std::to_string(state_.size()));
  if (!fs::exists(index))
    throw refuse(index, "missing: the outputs up to the checkpoint are not beside it (restart in the run's "
                        "directory, with its dem.h5 and dem_parts/)");
  std::set<std::string> part_files;
  // every file read below is checked against its seal first (io/sealed_file.hpp): a damaged one
  // is refused here, never decoded by libhdf5
  check_sealed_file(index, "checkpoint");
  std::set<std::string> sealed_sources;
  try {
    H5::Exception::dontPrint();
    H5::H5File f(index.string(), H5F_ACC_RDONLY);
    std::uint64_t id = 0;
    if (f.attrExists("run_id")) f.openAttribute("run_id").read(H5::PredType::NATIVE_UINT64, &id);
    if (id != run_id_)
      throw refuse(index, "written by another run than the checkpoint (a new run in this directory after it?)");
    // the rows, through the index's virtual datasets (each source file checked: a missing one
    // would read as NaN)
    for (std::size_t s = 0; s < state_.size(); ++s) {
      const std::string G = "/" + state_[s].group;
      if (!f.nameExists(state_[s].group)) throw refuse(index, G + " is missing");
      const H5::Group g = f.openGroup(G);
      Table& t = series_[s];
      for (std::size_t c = 0; c < t.names.size(); ++c) {
        if (!g.nameExists(t.names[c]))
          throw refuse(index, G + "/" + t.names[c] + " is missing: the outputs are not those of this scene's world");
        const H5::DataSet ds = g.openDataSet(t.names[c]);
        for (const std::string& src : virtual_sources(ds)) {
          if (!fs::exists(source_dir / src)) throw refuse(source_dir / src, "missing (a file of the run's time series)");
          if (sealed_sources.insert(src).second) check_sealed_file(source_dir / src, "checkpoint");
        }
        const std::vector<double> v = read_dataset(g, t.names[c]);
        if (v.size() < at.series_rows[s])
          throw refuse(index, G + " holds " + std::to_string(v.size()) + " rows, the checkpoint says " +
                                  std::to_string(at.series_rows[s]));
        t.columns[c].assign(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(at.series_rows[s]));
      }
    }
    // the snapshots, through the index's links to their parts
    const H5::Group links = f.openGroup("/snapshots");
    for (std::size_t k = 0; k < at.snapshots; ++k) {
      SnapshotRecord r;
      r.name = numbered(k);
      r.file = external_link_file(links, r.name);
      if (r.file.empty()) throw refuse(index, "/snapshots/" + r.name + " is missing");
      const fs::path part = source_dir / r.file;
      if (!fs::exists(part)) throw refuse(part, "missing (it holds snapshot " + r.name + ")");
      if (sealed_sources.insert(r.file).second) check_sealed_file(part, "checkpoint");
      H5::H5File pf(part.string(), H5F_ACC_RDONLY);
      const H5::Group g = pf.openGroup("/snapshots/" + r.name);
      double t = 0.0;
      g.openAttribute("time_s").read(H5::PredType::NATIVE_DOUBLE, &t);
      long long step = 0;
      g.openAttribute("step").read(H5::PredType::NATIVE_LLONG, &step);
      r.t = t;
      r.step = static_cast<std::uint64_t>(step);
      r.xdmf = read_text(pf.openGroup("/part/xdmf"), r.name);
      part_files.insert(r.file);
      snapshots_.push_back(std::move(r));
    }
  } catch (const H5::Exception& e) {
    throw refuse(index, "not readable as the run's outputs (" + e.getDetailMsg() + ")");
  }
  if (series_.front().rows() > 0) last_record_step_ = static_cast<std::uint64_t>(series_.front().columns[1].back());
  // numbering goes on after every file of this run in the directory (none is overwritten)
  const std::string prefix = run_prefix(run_id_), rows = prefix + "rows-";
  std::error_code ec;
  if (fs::is_directory(source_dir / "dem_parts", ec))
    for (const auto& e : fs::directory_iterator(source_dir / "dem_parts", ec)) {
      const std::string n = e.path().filename().string();
      if (n.size() == rows.size() + 9 && n.compare(0, rows.size(), rows) == 0)
        next_rows_ = std::max<std::size_t>(next_rows_, std::stoul(n.substr(rows.size(), 6)) + 1);
      else if (n.size() == prefix.size() + 9 && n.compare(0, prefix.size(), prefix) == 0)
        next_part_ = std::max<std::size_t>(next_part_, std::stoul(n.substr(prefix.size(), 6)) + 1);
    }
  // into DIR: the snapshot parts (linked: they never change; copied across filesystems)
  fs::create_directories(files_.parts);
  if (!fs::equivalent(source_dir / "dem_parts", files_.parts, ec)) {
    for (const std::string& file : part_files) {
      const fs::path from = source_dir / file, to = dir_ / file;
      fs::remove(to, ec);
      fs::create_hard_link(from, to, ec);
      if (ec) fs::copy_file(from, to, fs::copy_options::overwrite_existing);
    }
  }
}

DemOutput::~DemOutput() {
  if (!live_) return;
  try {
    live_->close();
  } catch (...) {  // nothing to report from a destructor; the temporary is removed below
  }
  live_.reset();
  std::error_code ec;
  fs::remove(live_tmp_, ec);
}

void DemOutput::add_hook(DemSnapshotHook* hook) { hooks_.push_back(hook); }

void DemOutput::open_live_part() {
  if (live_) return;
  fs::create_directories(files_.parts);
  live_tmp_ = temporary_name_for(files_.parts / file_name("", next_part_));
  h5_guard("creating " + live_tmp_.string(), [&] {
    H5::Exception::dontPrint();
    // in memory until the part is closed (write_h5_image: one checked write of the whole part)
    live_ = std::make_unique<H5::H5File>(new_in_memory_file("dem_part"));
    live_->createGroup("/snapshots");
  });
}

namespace {
// No non-finite number reaches a time series (an energy overflows long before a state does: a
// sphere spinning at 1e300 rad/s has a finite state and an infinite rotational energy). The run
// faults here (dem::SimulationError: the session publishes the outputs as "faulted", exit 1),
// naming the column and the particle whose motion overflows.
void check_finite_row(const dem::World& world, const std::vector<std::string>& names,
                      const std::vector<double>& row) {
  for (std::size_t c = 0; c < row.size(); ++c) {
    if (std::isfinite(row[c])) continue;
    const dem::Particles& p = world.particles();
    std::uint32_t culprit = std::numeric_limits<std::uint32_t>::max();
    std::string details = "no particle's own motion overflows: a wall's motion or load does (its speed or its "
                          "contacts' stiffness is outside what the time step resolves)";
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double spin = p.inv_inertia[i] > 0.0 ? p.omega[i].squaredNorm() / p.inv_inertia[i] : 0.0;
      const double e = p.mass[i] * p.v[i].squaredNorm() + spin;
      if (!std::isfinite(e)) {
        culprit = p.id[i];
        details = "particle " + std::to_string(p.id[i]) + ": |v| = " + num(p.v[i].norm()) + " m/s, |omega| = " +
                  num(p.omega[i].norm()) + " rad/s, so its kinetic energy overflows; give speeds that move a "
                  "particle well under its radius per time step";
        break;
      }
    }
    throw dem::SimulationError("the time series column " + names[c] + " is " + num(row[c]) + " at step " +
                                   std::to_string(world.step_count()) + " (t = " + num(world.time_s()) + " s)",
                               world.step_count(), culprit, details);
  }
}
}  // namespace

void DemOutput::record(const dem::World& world) {
  if (done_) throw std::logic_error("DemOutput: record after finish");
  const std::vector<double> row = dem_timeseries_row(world);
  check_finite_row(world, series_.front().names, row);
  Table& t = series_.front();
  for (std::size_t c = 0; c < row.size(); ++c) t.columns[c].push_back(row[c]);
  last_record_step_ = world.step_count();
}

void DemOutput::record(std::size_t series, const std::vector<double>& row) {
  if (done_) throw std::logic_error("DemOutput: record after finish");
  if (series == 0 || series >= series_.size())
    throw std::invalid_argument("DemOutput: no series " + std::to_string(series));
  Table& t = series_[series];
  if (row.size() != t.columns.size())
    throw std::invalid_argument("DemOutput: a row of " + std::to_string(row.size()) + " values for series '" +
                                state_[series].group + "' of " + std::to_string(t.columns.size()) + " columns");
  for (std::size_t c = 0; c < row.size(); ++c) t.columns[c].push_back(row[c]);
}

void DemOutput::snapshot(const dem::World& world) {
  if (done_) throw std::logic_error("DemOutput: snapshot after finish");
  open_live_part();
  SnapshotRecord entry;
  entry.name = numbered(snapshots_.size());
  entry.t = world.time_s();
  entry.step = world.step_count();
  const std::string path = "/snapshots/" + entry.name;
  const dem::Particles& p = world.particles();
  const std::size_t n = p.size();
  // rows by persistent id: a particle keeps its row in every snapshot although the engine
  // renumbers its arrays for locality
  std::vector<std::size_t> index_of_row(n);
  for (std::size_t i = 0; i < n; ++i) index_of_row[p.id[i]] = i;
  std::vector<double> x, v, w, r(n);
  std::vector<int> cls(n), id(n), clump(n);
  x.reserve(3 * n);
  v.reserve(3 * n);
  w.reserve(3 * n);
  for (std::size_t row = 0; row < n; ++row) {
    const std::size_t i = index_of_row[row];
    push(x, p.x[i]);
    push(v, p.v[i]);
    push(w, p.omega[i]);
    r[row] = p.radius[i];
    cls[row] = p.class_id[i];
    id[row] = static_cast<int>(p.id[i]);
    clump[row] = p.clump[i];
  }
  std::size_t wall_vertices = 0, wall_triangles = 0;
  DemSnapshotXdmf extra;
  h5_guard("writing snapshot " + path, [&] {
    H5::Group g = live_->createGroup(path);
    write_dataset_2d(g, "position_m", x, n, 3);
    write_dataset_2d(g, "velocity_m_s", v, n, 3);
    write_dataset_2d(g, "omega_rad_s", w, n, 3);
    write_dataset(g, "radius_m", r);
    write_dataset(g, "class_id", cls);
    write_dataset(g, "id", id);
    write_dataset(g, "clump", clump);
    write_attribute(g, "time_s", entry.t);
    write_int_attribute(g, "step", static_cast<long long>(entry.step));
    if (info_.write_wall_geometry && world.wall_set_count() > 0) {
      const WallMesh mesh = wall_mesh(world);
      H5::Group wg = g.createGroup("walls");
      wall_vertices = mesh.vertices.size() / 3;
      wall_triangles = mesh.set.size();
      write_dataset_2d(wg, "vertices_m", mesh.vertices, wall_vertices, 3);
      write_dataset_2d(wg, "triangles", mesh.triangles, wall_triangles, 3);
      write_dataset(wg, "wall_set", mesh.set);
    }
    for (DemSnapshotHook* h : hooks_) {
      const DemSnapshotXdmf more = h->write(g, world, files_.h5.filename().string(), path, n);
      extra.particle_attributes += more.particle_attributes;
      extra.grids += more.grids;
    }
  });
  // this snapshot's time step of the XDMF temporal collection
  const std::string h5 = files_.h5.filename().string();
  const std::string N = std::to_string(n);
  std::ostringstream s;
  s << "      <Grid Name=\"snapshot_" << entry.name << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
    << "        <Time Value=\"" << num(entry.t) << "\"/>\n"
    << "        <Grid Name=\"particles\" GridType=\"Uniform\">\n"
    << "          <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N
    << "\" NodesPerElement=\"1\"/>\n"
    << "          <Geometry GeometryType=\"XYZ\">\n            "
    << data_item(N + " 3", "Float", 8, h5, path + "/position_m") << "\n          </Geometry>\n";
  struct Scalar {
    const char* name;
    const char* type;
    int precision;
  };
  for (const Scalar& a : {Scalar{"class_id", "Int", 4}, Scalar{"radius_m", "Float", 8}, Scalar{"id", "Int", 4},
                          Scalar{"clump", "Int", 4}})
    s << "          <Attribute Name=\"" << a.name << "\" AttributeType=\"Scalar\" Center=\"Node\">\n            "
      << data_item(N, a.type, a.precision, h5, path + "/" + a.name) << "\n          </Attribute>\n";
  for (const char* a : {"velocity_m_s", "omega_rad_s"})
    s << "          <Attribute Name=\"" << a << "\" AttributeType=\"Vector\" Center=\"Node\">\n            "
      << data_item(N + " 3", "Float", 8, h5, path + "/" + a) << "\n          </Attribute>\n";
  s << extra.particle_attributes;
  s << "        </Grid>\n";
  if (wall_triangles > 0) {
    const std::string T = std::to_string(wall_triangles), V = std::to_string(wall_vertices);
    s << "        <Grid Name=\"walls\" GridType=\"Uniform\">\n"
      << "          <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << T << "\" NodesPerElement=\"3\">\n            "
      << data_item(T + " 3", "Int", 4, h5, path + "/walls/triangles") << "\n          </Topology>\n"
      << "          <Geometry GeometryType=\"XYZ\">\n            "
      << data_item(V + " 3", "Float", 8, h5, path + "/walls/vertices_m") << "\n          </Geometry>\n"
      << "          <Attribute Name=\"wall_set\" AttributeType=\"Scalar\" Center=\"Cell\">\n            "
      << data_item(T, "Int", 4, h5, path + "/walls/wall_set") << "\n          </Attribute>\n"
      << "        </Grid>\n";
  }
  s << extra.grids;
  s << "      </Grid>\n";
  entry.xdmf = s.str();
  snapshots_.push_back(std::move(entry));
  // the live part is held in memory until it is closed: a long stretch between publications
  // closes it once it holds 64 MiB (the index links it at the next publication), so that memory
  // stays bounded by that and not by the run's length
  constexpr hsize_t max_live_part_bytes = hsize_t{64} << 20;
  if (live_) {
    hsize_t bytes = 0;
    h5_guard("sizing the part " + live_tmp_.string(), [&] { bytes = live_->getFileSize(); });
    if (bytes > max_live_part_bytes) close_live_part();
  }
}

DemOutputPosition DemOutput::position() const {
  DemOutputPosition p;
  p.run_id = run_id_;
  for (const Table& t : series_) p.series_rows.push_back(t.rows());
  p.snapshots = snapshots_.size();
  return p;
}

void DemOutput::close_live_part() {
  if (!live_) return;
  const std::string name = file_name("", next_part_);
  const std::string file = files_.parts.filename().string() + "/" + name;
  h5_guard("closing the part " + live_tmp_.string(), [&] {
    H5::H5File& f = *live_;
    H5::Group meta = f.createGroup("/part");
    write_attribute(meta, "format", std::string(kPartFormat) + ": snapshots of one stretch of a run; read them through dem.h5");
    write_u64_attribute(meta, "run_id", run_id_);
    write_u64_attribute(meta, "part", next_part_);
    H5::Group xg = meta.createGroup("xdmf");
    for (const SnapshotRecord& r : snapshots_)
      if (r.file.empty()) write_text(xg, r.name, r.xdmf);
    try {
      write_h5_image(f, live_tmp_);
    } catch (const WriteError& e) {
      std::error_code ec;
      fs::remove(live_tmp_, ec);
      throw WriteError(files_.parts / name, e.action, e.code);
    } catch (...) {
      std::error_code ec;
      fs::remove(live_tmp_, ec);
      throw;
    }
    f.close();
  });
  live_.reset();
  fs::rename(live_tmp_, files_.parts / name);
  live_tmp_.clear();
  for (SnapshotRecord& r : snapshots_)
    if (r.file.empty()) r.file = file;
  ++next_part_;
}

void DemOutput::publish_rows(std::vector<std::string>& superseded) {
  bool fresh = false;
  for (std::size_t s = 0; s < state_.size(); ++s) fresh = fresh || series_[s].rows() > state_[s].published;
  if (!fresh) return;
  RowFile merged;
  merged.level = 0;
  for (std::size_t s = 0; s < state_.size(); ++s) {
    merged.first.push_back(state_[s].published);
    merged.rows.push_back(series_[s].rows() - state_[s].published);
  }
  // a binary counter over the files: two of the same level become one of the next
  while (!pieces_.empty() && pieces_.back().level == merged.level) {
    const RowFile& older = pieces_.back();
    for (std::size_t s = 0; s < state_.size(); ++s) {
      merged.rows[s] += older.rows[s];
      merged.first[s] = older.first[s];
    }
    ++merged.level;
    superseded.push_back(older.file);
    pieces_.pop_back();
  }
  const std::string name = file_name("rows-", next_rows_);
  merged.file = files_.parts.filename().string() + "/" + name;
  fs::create_directories(files_.parts);
  h5_guard("writing the rows " + name, [&] {
    write_h5_atomically(files_.parts / name, [&](H5::H5File& f) {
      for (std::size_t s = 0; s < state_.size(); ++s) {
        const Table& t = series_[s];
        H5::Group g = f.createGroup("/" + state_[s].group);
        write_u64_attribute(g, "first_row", merged.first[s]);
        write_u64_attribute(g, "rows", merged.rows[s]);
        const auto a = static_cast<std::ptrdiff_t>(merged.first[s]);
        const auto b = static_cast<std::ptrdiff_t>(merged.first[s] + merged.rows[s]);
        for (std::size_t c = 0; c < t.names.size(); ++c)
          write_dataset(g, t.names[c], std::vector<double>(t.columns[c].begin() + a, t.columns[c].begin() + b));
      }
      H5::Group meta = f.createGroup("/part");
      write_attribute(meta, "format", std::string(kPartFormat) + ": time-series rows of a run; read them through dem.h5");
      write_u64_attribute(meta, "run_id", run_id_);
    });
  });
  ++next_rows_;
  pieces_.push_back(std::move(merged));
  for (std::size_t s = 0; s < state_.size(); ++s) state_[s].published = series_[s].rows();
}

void DemOutput::write_csvs() {
  for (std::size_t s = 0; s < state_.size(); ++s) {
    SeriesState& st = state_[s];
    const Table& t = series_[s];
    if (!st.csv_started) {
      write_text_atomically(st.csv, csv_header(t) + csv_rows(t, 0, st.published));
      st.csv_started = true;
    } else if (st.published > st.in_csv) {
      append_text(st.csv, csv_rows(t, st.in_csv, st.published));
    }
    st.in_csv = st.published;
  }
}

void DemOutput::write_index(H5::H5File& f, const dem::World& world, const std::string& status,
                            const dem::SimulationError* fault) const {
  write_provenance(f, info_.scene_text);
  write_attribute(f, "scene_source", info_.scene_source);
  write_attribute(f, "scene_name", info_.scene_name);
  write_attribute(f, "status", status);
  write_attribute(f, "units", std::string("SI (m, kg, s, N, N m, rad/s, J)"));
  write_attribute(f, "particle_rows", std::string("persistent id (snapshot row k = particle id k)"));
  write_attribute(f, "layout",
                  std::string("index: /timeseries and /walls are virtual datasets, /snapshots/NNNNNN external "
                              "links, over the files in dem_parts/ (keep the directory together)"));
  write_u64_attribute(f, "run_id", run_id_);
  const auto& dt = world.time_step();
  write_int_attribute(f, "particles", static_cast<long long>(world.particles().size()));
  write_attribute(f, "dt_s", dt.dt_s);
  write_attribute(f, "dt_crit_s", dt.dt_crit_s);
  write_attribute(f, "dt_ratio", dt.ratio);
  write_attribute(f, "dt_limited_by", dt.limited_by);
  write_int_attribute(f, "threads", world.threads());
  write_int_attribute(f, "steps", static_cast<long long>(world.step_count()));
  write_attribute(f, "t_end_s", world.time_s());
  std::size_t published = 0;
  for (const SnapshotRecord& r : snapshots_) published += r.file.empty() ? 0 : 1;
  write_int_attribute(f, "snapshot_count", static_cast<long long>(published));
  write_int_attribute(f, "publications", static_cast<long long>(publications_ + 1));
  if (fault) {
    write_attribute(f, "fault_message", std::string(fault->what()));
    write_int_attribute(f, "fault_step", static_cast<long long>(fault->step()));
    write_int_attribute(f, "fault_particle_id", static_cast<long long>(fault->particle_id()));
    write_attribute(f, "fault_details", fault->details());
    write_int_attribute(f, "last_good_snapshot_step", static_cast<long long>(last_snapshot_step()));
  }
  // one column of series s as virtual rows over the row files, into column `col` of a 2-D dataset
  auto sources = [&](std::size_t s, const std::string& column, hsize_t col) {
    std::vector<VirtualRows> v;
    for (const RowFile& p : pieces_) v.push_back({p.file, "/" + state_[s].group + "/" + column, p.rows[s], p.rows[s], p.first[s], col});
    return v;
  };
  for (std::size_t s = 0; s < state_.size(); ++s) {
    H5::Group g = f.createGroup("/" + state_[s].group);
    const hsize_t rows = state_[s].published;
    for (const std::string& column : series_[s].names) write_virtual_rows(g, column, rows, 0, sources(s, column, 0));
  }
  H5::Group walls = f.createGroup("/walls");
  const hsize_t rows = state_.front().published;
  const std::vector<std::string>& names = series_.front().names;
  for (std::size_t k = 0; k < world.wall_set_count(); ++k) {
    const dem::WallSet& def = world.wall_set(k);
    H5::Group g = walls.createGroup(sanitize(def.name));
    write_attribute(g, "name", def.name);
    write_int_attribute(g, "index", static_cast<long long>(k));
    write_int_attribute(g, "elements", static_cast<long long>(def.element_count()));
    const Vec3 a = world.wall_state(k).axis;
    write_dataset(g, "axis", std::vector<double>{a.x(), a.y(), a.z()});
    const std::size_t c0 = dem_timeseries_first_wall_column + dem_timeseries_columns_per_wall * k;
    auto three = [&](std::size_t first) {
      std::vector<VirtualRows> v;
      for (hsize_t d = 0; d < 3; ++d) {
        const auto more = sources(0, names[first + d], d);
        v.insert(v.end(), more.begin(), more.end());
      }
      return v;
    };
    write_virtual_rows(g, "t_s", rows, 0, sources(0, names[0], 0));
    write_virtual_rows(g, "force_N", rows, 3, three(c0));
    write_virtual_rows(g, "torque_Nm", rows, 3, three(c0 + 3));
    write_virtual_rows(g, "torque_axis_Nm", rows, 0, sources(0, names[c0 + 6], 0));
    write_virtual_rows(g, "omega_rad_s", rows, 0, sources(0, names[c0 + 7], 0));
    write_virtual_rows(g, "contacts", rows, 0, sources(0, names[c0 + 8], 0));
    write_virtual_rows(g, "work_J", rows, 0, sources(0, names[c0 + 9], 0));
  }
  H5::Group snaps = f.createGroup("/snapshots");
  for (const SnapshotRecord& r : snapshots_) {
    if (r.file.empty()) continue;  // in the live part: not published yet
    const std::string target = "/snapshots/" + r.name;
    if (H5Lcreate_external(r.file.c_str(), target.c_str(), snaps.getId(), r.name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
      throw H5::GroupIException("write_index", "H5Lcreate_external failed for " + target);
  }
}

std::string DemOutput::xdmf_text() const {
  std::ostringstream s;
  s << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<!-- thixodem DEM output: particles (Polyvertex) and walls (Triangle) per snapshot; "
       "ParaView: open with the Xdmf reader, Glyph (Sphere, scale by radius_m x 2), colour by "
       "class_id -->\n"
    << "<Xdmf Version=\"2.0\">\n  <Domain>\n"
    << "    <Grid Name=\"" << sanitize(info_.scene_name)
    << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const SnapshotRecord& r : snapshots_)
    if (!r.file.empty()) s << r.xdmf;
  s << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return s.str();
}

void DemOutput::publish_with(const dem::World& world, const std::string& status, const dem::SimulationError* fault,
                             bool cut_back) {
  if (done_) throw std::logic_error("DemOutput: publish after finish");
  // the data files first (the index written next points into them), then the CSV, the index
  // and the XDMF; the files the index no longer needs go last
  close_live_part();
  std::vector<std::string> superseded;
  publish_rows(superseded);
  write_csvs();
  // the XDMF names only snapshots the index links: after the index when the run grows, before
  // it when a restart cuts the outputs back
  if (cut_back) write_text_atomically(files_.xdmf, xdmf_text());
  h5_guard("writing the index " + files_.h5.string(), [&] {
    write_h5_atomically(files_.h5, [&](H5::H5File& f) { write_index(f, world, status, fault); });
  });
  if (!cut_back) write_text_atomically(files_.xdmf, xdmf_text());
  ++publications_;
  std::error_code ec;
  for (const std::string& file : superseded) fs::remove(dir_ / file, ec);
  if (replaces_earlier_run_) {  // the outputs of an earlier run in DIR are replaced now: its files go
    replaces_earlier_run_ = false;
    const std::string mine = run_prefix(run_id_);
    for (const auto& e : fs::directory_iterator(files_.parts, ec)) {
      const std::string n = e.path().filename().string();
      if (n.compare(0, mine.size(), mine) != 0) fs::remove(e.path(), ec);
    }
  }
}

void DemOutput::publish(const dem::World& world) { publish_with(world, "running", nullptr); }

void DemOutput::publish_interrupted(const dem::World& world) { publish_with(world, "interrupted", nullptr); }

DemOutputFiles DemOutput::finish(const dem::World& world) {
  publish_with(world, "complete", nullptr);
  done_ = true;
  return files_;
}

DemOutputFiles DemOutput::finish_faulted(const dem::World& world, const dem::SimulationError& f) {
  publish_with(world, "faulted", &f);
  done_ = true;
  return files_;
}

}  // namespace thixodem::io
