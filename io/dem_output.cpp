#include "io/dem_output.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "io/atomic_file.hpp"
#include "io/hdf5_writer.hpp"

namespace thixodem::io {
namespace {
namespace fs = std::filesystem;
using dem::Vec3;

std::string sanitize(const std::string& name) {
  std::string s = name.empty() ? std::string("wall") : name;
  for (char& c : s)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) c = '_';
  return s;
}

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
  return {dir / "dem.h5", dir / "dem.xdmf", dir / "dem_timeseries.csv"};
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

// ---------------------------------------------------------------------------------------------

DemOutput::DemOutput(const fs::path& dir, const dem::World& world, DemOutputInfo info)
    : files_(dem_output_files(dir)), info_(std::move(info)) {
  if (!world.initialized()) throw std::logic_error("DemOutput: initialise the world first");
  fs::create_directories(dir);
  tmp_h5_ = temporary_name_for(files_.h5);
  for (const auto& name : dem_timeseries_columns(world)) series_.add_column(name, {});
  h5_guard("creating " + tmp_h5_.string(), [&] {
    H5::Exception::dontPrint();
    file_ = std::make_unique<H5::H5File>(tmp_h5_.string(), H5F_ACC_TRUNC);
    file_->createGroup("/snapshots");
  });
}

DemOutput::~DemOutput() {
  if (done_) return;
  try {
    if (file_) file_->close();
  } catch (...) {  // nothing to report from a destructor; the temporary is removed below
  }
  file_.reset();
  std::error_code ec;
  fs::remove(tmp_h5_, ec);
}

void DemOutput::add_hook(DemSnapshotHook* hook) { hooks_.push_back(hook); }

void DemOutput::record(const dem::World& world) {
  if (done_) throw std::logic_error("DemOutput: record after finish");
  const std::vector<double> row = dem_timeseries_row(world);
  for (std::size_t c = 0; c < row.size(); ++c) series_.columns[c].push_back(row[c]);
  last_record_step_ = world.step_count();
}

void DemOutput::resume_rows(const Table& earlier) {
  if (done_) throw std::logic_error("DemOutput: resume_rows after finish");
  if (series_.rows() != 0) throw std::logic_error("DemOutput: resume_rows after record");
  if (earlier.names != series_.names)
    throw std::invalid_argument("the time-series columns are not those of this world");
  series_.columns = earlier.columns;
}

void DemOutput::snapshot(const dem::World& world) {
  if (done_) throw std::logic_error("DemOutput: snapshot after finish");
  char name[32];
  std::snprintf(name, sizeof name, "/snapshots/%06zu", snapshots_.size());
  SnapshotEntry entry;
  entry.path = name;
  entry.t = world.time_s();
  entry.step = world.step_count();
  const dem::Particles& p = world.particles();
  const std::size_t n = p.size();
  entry.particles = n;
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
  h5_guard("writing snapshot " + entry.path, [&] {
    H5::Group g = file_->createGroup(entry.path);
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
      entry.wall_vertices = mesh.vertices.size() / 3;
      entry.wall_triangles = mesh.set.size();
      write_dataset_2d(wg, "vertices_m", mesh.vertices, entry.wall_vertices, 3);
      write_dataset_2d(wg, "triangles", mesh.triangles, entry.wall_triangles, 3);
      write_dataset(wg, "wall_set", mesh.set);
    }
    for (DemSnapshotHook* h : hooks_) {
      const DemSnapshotXdmf more = h->write(g, world, files_.h5.filename().string(), entry.path, n);
      entry.extra.particle_attributes += more.particle_attributes;
      entry.extra.grids += more.grids;
    }
    file_->flush(H5F_SCOPE_GLOBAL);
  });
  snapshots_.push_back(std::move(entry));
}

std::string DemOutput::xdmf_text() const {
  const std::string h5 = files_.h5.filename().string();
  std::ostringstream s;
  s << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<!-- thixodem DEM output: particles (Polyvertex) and walls (Triangle) per snapshot; "
       "ParaView: open with the Xdmf reader, Glyph (Sphere, scale by radius_m x 2), colour by "
       "class_id -->\n"
    << "<Xdmf Version=\"2.0\">\n  <Domain>\n"
    << "    <Grid Name=\"" << sanitize(info_.scene_name)
    << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& e : snapshots_) {
    const std::string N = std::to_string(e.particles);
    const std::string& g = e.path;
    s << "      <Grid Name=\"snapshot_" << g.substr(g.rfind('/') + 1)
      << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "        <Time Value=\"" << num(e.t) << "\"/>\n"
      << "        <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "          <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N
      << "\" NodesPerElement=\"1\"/>\n"
      << "          <Geometry GeometryType=\"XYZ\">\n            "
      << data_item(N + " 3", "Float", 8, h5, g + "/position_m") << "\n          </Geometry>\n";
    struct Scalar {
      const char* name;
      const char* type;
      int precision;
    };
    for (const Scalar& a : {Scalar{"class_id", "Int", 4}, Scalar{"radius_m", "Float", 8},
                            Scalar{"id", "Int", 4}, Scalar{"clump", "Int", 4}})
      s << "          <Attribute Name=\"" << a.name
        << "\" AttributeType=\"Scalar\" Center=\"Node\">\n            "
        << data_item(N, a.type, a.precision, h5, g + "/" + a.name) << "\n          </Attribute>\n";
    for (const char* a : {"velocity_m_s", "omega_rad_s"})
      s << "          <Attribute Name=\"" << a << "\" AttributeType=\"Vector\" Center=\"Node\">\n            "
        << data_item(N + " 3", "Float", 8, h5, g + "/" + a) << "\n          </Attribute>\n";
    s << e.extra.particle_attributes;
    s << "        </Grid>\n";
    if (e.wall_triangles > 0) {
      const std::string T = std::to_string(e.wall_triangles), V = std::to_string(e.wall_vertices);
      s << "        <Grid Name=\"walls\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << T
        << "\" NodesPerElement=\"3\">\n            "
        << data_item(T + " 3", "Int", 4, h5, g + "/walls/triangles") << "\n          </Topology>\n"
        << "          <Geometry GeometryType=\"XYZ\">\n            "
        << data_item(V + " 3", "Float", 8, h5, g + "/walls/vertices_m") << "\n          </Geometry>\n"
        << "          <Attribute Name=\"wall_set\" AttributeType=\"Scalar\" Center=\"Cell\">\n            "
        << data_item(T, "Int", 4, h5, g + "/walls/wall_set") << "\n          </Attribute>\n"
        << "        </Grid>\n";
    }
    s << e.extra.grids;
    s << "      </Grid>\n";
  }
  s << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return s.str();
}

DemOutputFiles DemOutput::finish(const dem::World& world) {
  return close_and_publish(world, "complete", nullptr);
}

DemOutputFiles DemOutput::finish_faulted(const dem::World& world, const dem::SimulationError& f) {
  return close_and_publish(world, "faulted", &f);
}

DemOutputFiles DemOutput::close_and_publish(const dem::World& world, const std::string& status,
                                            const dem::SimulationError* fault) {
  if (done_) throw std::logic_error("DemOutput: finished twice");
  h5_guard("finishing " + tmp_h5_.string(), [&] {
    H5::H5File& f = *file_;
    write_provenance(f, info_.scene_text);
    write_attribute(f, "scene_source", info_.scene_source);
    write_attribute(f, "scene_name", info_.scene_name);
    write_attribute(f, "status", status);
    write_attribute(f, "units", std::string("SI (m, kg, s, N, N m, rad/s, J)"));
    write_attribute(f, "particle_rows", std::string("persistent id (snapshot row k = particle id k)"));
    const auto& dt = world.time_step();
    write_int_attribute(f, "particles", static_cast<long long>(world.particles().size()));
    write_attribute(f, "dt_s", dt.dt_s);
    write_attribute(f, "dt_crit_s", dt.dt_crit_s);
    write_attribute(f, "dt_ratio", dt.ratio);
    write_attribute(f, "dt_limited_by", dt.limited_by);
    write_int_attribute(f, "threads", world.threads());
    write_int_attribute(f, "steps", static_cast<long long>(world.step_count()));
    write_attribute(f, "t_end_s", world.time_s());
    write_int_attribute(f, "snapshot_count", static_cast<long long>(snapshots_.size()));
    if (fault) {
      write_attribute(f, "fault_message", std::string(fault->what()));
      write_int_attribute(f, "fault_step", static_cast<long long>(fault->step()));
      write_int_attribute(f, "fault_particle_id", static_cast<long long>(fault->particle_id()));
      write_attribute(f, "fault_details", fault->details());
      write_int_attribute(f, "last_good_snapshot_step", static_cast<long long>(last_snapshot_step()));
    }
    H5::Group ts = f.createGroup("/timeseries");
    write_table(ts, series_);
    H5::Group walls = f.createGroup("/walls");
    const std::size_t rows = series_.rows();
    for (std::size_t k = 0; k < world.wall_set_count(); ++k) {
      const dem::WallSet& def = world.wall_set(k);
      H5::Group g = walls.createGroup(sanitize(def.name));
      write_attribute(g, "name", def.name);
      write_int_attribute(g, "index", static_cast<long long>(k));
      write_int_attribute(g, "elements", static_cast<long long>(def.element_count()));
      const Vec3 a = world.wall_state(k).axis;
      write_dataset(g, "axis", std::vector<double>{a.x(), a.y(), a.z()});
      const std::size_t c0 = dem_timeseries_first_wall_column + dem_timeseries_columns_per_wall * k;
      std::vector<double> F, T;
      F.reserve(3 * rows);
      T.reserve(3 * rows);
      for (std::size_t r = 0; r < rows; ++r) {
        for (std::size_t d = 0; d < 3; ++d) F.push_back(series_.columns[c0 + d][r]);
        for (std::size_t d = 0; d < 3; ++d) T.push_back(series_.columns[c0 + 3 + d][r]);
      }
      write_dataset(g, "t_s", series_.columns[0]);
      write_dataset_2d(g, "force_N", F, rows, 3);
      write_dataset_2d(g, "torque_Nm", T, rows, 3);
      write_dataset(g, "torque_axis_Nm", series_.columns[c0 + 6]);
      write_dataset(g, "omega_rad_s", series_.columns[c0 + 7]);
      write_dataset(g, "contacts", series_.columns[c0 + 8]);
      write_dataset(g, "work_J", series_.columns[c0 + 9]);
    }
    f.close();
  });
  file_.reset();
  // CSV and XDMF under temporary names first; then the three renames (all, or — on an error
  // before them — none)
  const fs::path tmp_csv = temporary_name_for(files_.csv), tmp_xdmf = temporary_name_for(files_.xdmf);
  auto write_text = [](const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open " + p.string() + " for writing");
    out << text;
    out.close();
    if (!out) throw std::runtime_error("write failed: " + p.string());
  };
  try {
    write_text(tmp_csv, to_csv(series_));
    write_text(tmp_xdmf, xdmf_text());
    fs::rename(tmp_h5_, files_.h5);
    fs::rename(tmp_csv, files_.csv);
    fs::rename(tmp_xdmf, files_.xdmf);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp_csv, ec);
    fs::remove(tmp_xdmf, ec);
    fs::remove(tmp_h5_, ec);
    done_ = true;
    throw;
  }
  done_ = true;
  return files_;
}

// ---------------------------------------------------------------------------------------------


}  // namespace thixodem::io
