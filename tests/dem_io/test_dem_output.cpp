// The DEM output (io/dem_output.hpp) through the run loop (driver/dem_run.hpp): the HDF5 index
// and its parts, the XDMF sidecar and the CSV are written, readable and consistent (every XDMF
// DataItem names an existing dataset of that size, the virtual time series equals the CSV);
// the time series follows free fall exactly (velocity Verlet is exact for constant
// acceleration); a run that fails before its first publication leaves no result file; a NaN
// fault keeps the last good snapshot and says so.
#include <catch2/catch.hpp>

#include <H5Cpp.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/world.hpp"
#include "dem_io_support.hpp"
#include "driver/dem_run.hpp"
#include "io/atomic_file.hpp"
#include "io/dem_output.hpp"
#include "io/hdf5_writer.hpp"
#include "io/scene_dem.hpp"
#include "tests/support/cli_process.hpp"

using namespace dem_io_test;
namespace io = thixodem::io;
namespace dem = thixodem::dem;
namespace driver = thixodem::driver;
using dem::Vec3;

namespace {

using test_support::slurp;

// Temporaries ("....tmp.<pid>") anywhere under `dir`: none may be left by a run that ended.
std::size_t temporaries_in(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) ++n;
  return n;
}

// Dimensions of an HDF5 dataset.
std::vector<hsize_t> dims_of(const H5::H5File& f, const std::string& path) {
  H5::DataSet ds = f.openDataSet(path);
  H5::DataSpace sp = ds.getSpace();
  std::vector<hsize_t> d(static_cast<std::size_t>(sp.getSimpleExtentNdims()));
  sp.getSimpleExtentDims(d.data());
  return d;
}

double double_attribute(const H5::H5Object& o, const std::string& name) {
  double x = 0.0;
  o.openAttribute(name).read(H5::PredType::NATIVE_DOUBLE, &x);
  return x;
}

long long int_attribute(const H5::H5Object& o, const std::string& name) {
  long long x = 0;
  o.openAttribute(name).read(H5::PredType::NATIVE_LLONG, &x);
  return x;
}

// Three spheres well apart in a beaker (no contacts for the first steps).
std::unique_ptr<dem::World> small_world() {
  dem::WorldConfig c;
  c.dt_s = 1e-5;
  c.threads = 1;
  const dem::ContactParams p{1000.0, 300.0, 0.2, 0.0, 0.3};
  auto w = std::make_unique<dem::World>(c, p, p);
  w->add_particle(Vec3(0.0, 0.0, 0.010), 0.002, 2500.0);
  w->add_particle(Vec3(0.010, 0.0, 0.012), 0.002, 2500.0);
  w->add_particle(Vec3(-0.010, 0.005, 0.014), 0.0025, 2500.0, Vec3(0.01, 0.0, 0.0));
  w->add_wall_set(dem::make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w->add_wall_set(dem::make_cylinder("beaker", Vec3::Zero(), Vec3::UnitZ(), 0.030, 0.0, 0.050, false,
                                     false, dem::Containment::inside));
  w->initialize();
  return w;
}

io::DemOutputInfo info_for(const std::string& name) {
  io::DemOutputInfo info;
  info.scene_text = "# scene text of " + name;
  info.scene_source = name + ".toml";
  info.scene_name = name;
  return info;
}

// A hook as bonds/clumps would add: one dataset and one extra grid per snapshot.
struct MarkerHook final : io::DemSnapshotHook {
  int calls = 0;
  io::DemSnapshotXdmf write(H5::Group& g, const dem::World& w, const std::string& h5,
                            const std::string& path, std::size_t n) override {
    ++calls;
    std::vector<int> marker(n, 7);
    io::write_dataset(g, "marker", marker);
    (void)w;
    io::DemSnapshotXdmf x;
    x.particle_attributes = "          <Attribute Name=\"marker\" AttributeType=\"Scalar\" Center=\"Node\">"
                            "<DataItem Dimensions=\"" + std::to_string(n) +
                            "\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" + h5 + ":" +
                            path + "/marker</DataItem></Attribute>\n";
    return x;
  }
};

}  // namespace

TEST_CASE("free fall in the time series follows z0 - g t^2 / 2 and conserves energy") {
  dem::WorldConfig c;
  c.dt_s = 1e-4;
  c.threads = 1;
  const dem::ContactParams p{1000.0, 300.0, 0.2, 0.0, 0.3};
  dem::World w(c, p, p);
  const double z0 = 0.5;
  w.add_particle(Vec3(0.0, 0.0, z0), 0.002, 2500.0);
  w.initialize();
  const fs::path dir = scratch("freefall");
  io::DemOutput out(dir, w, info_for("freefall"));
  const driver::DemRunResult r = driver::run_dem(w, out, {200, 100, 10});
  REQUIRE_FALSE(r.faulted);
  const io::Table& t = out.timeseries();
  REQUIRE(t.rows() == 21);  // steps 0, 10, ..., 200
  const auto& ts = t.column("t_s");
  const auto& z = t.column("z_top_m");
  const auto& E = t.column("E_total_J");
  for (std::size_t k = 0; k < t.rows(); ++k) {
    CHECK(z[k] == Approx(z0 - 0.5 * 9.81 * ts[k] * ts[k]).margin(1e-13));
    CHECK(E[k] == Approx(E[0]).epsilon(1e-12));
  }
  CHECK(ts.back() == Approx(0.02).epsilon(1e-12));
}

TEST_CASE("the HDF5 file, the XDMF sidecar and the CSV are written and agree") {
  auto w = small_world();
  const fs::path dir = scratch("files");
  io::DemOutput out(dir, *w, info_for("files"));
  MarkerHook hook;
  out.add_hook(&hook);
  const driver::DemRunResult r = driver::run_dem(*w, out, {40, 10, 5});
  REQUIRE_FALSE(r.faulted);
  REQUIRE(fs::exists(r.files.h5));
  REQUIRE(fs::exists(r.files.xdmf));
  REQUIRE(fs::exists(r.files.csv));
  CHECK(temporaries_in(dir) == 0);
  CHECK(hook.calls == 5);  // snapshots at steps 0, 10, 20, 30, 40

  H5::H5File f(r.files.h5.string(), H5F_ACC_RDONLY);
  CHECK(io::read_string_attribute(f, "status") == "complete");
  CHECK(io::read_text(f, "scenario") == "# scene text of files");
  CHECK(!io::read_string_attribute(f, "thixodem_version").empty());
  CHECK(int_attribute(f, "snapshot_count") == 5);
  CHECK(int_attribute(f, "particles") == 3);
  CHECK(double_attribute(f, "dt_s") == 1e-5);
  // snapshot datasets and their shapes
  for (const char* v : {"position_m", "velocity_m_s", "omega_rad_s"})
    CHECK(dims_of(f, std::string("/snapshots/000004/") + v) == std::vector<hsize_t>{3, 3});
  for (const char* v : {"radius_m", "class_id", "id", "clump"})
    CHECK(dims_of(f, std::string("/snapshots/000004/") + v) == std::vector<hsize_t>{3});
  CHECK(double_attribute(f.openGroup("/snapshots/000004"), "time_s") == Approx(40 * 1e-5).epsilon(1e-12));
  // rows by persistent id: row k is particle id k, whatever the engine's current order
  const std::vector<double> x = io::read_dataset(f.openGroup("/snapshots/000004"), "position_m");
  for (std::uint32_t id = 0; id < 3; ++id) {
    const Vec3 ref = w->particles().x[w->index_of(id)];
    CHECK(x[3 * id + 2] == ref.z());
  }
  // time series: 9 rows (every 5 steps), one dataset per CSV column
  const std::vector<std::string> cols = io::dem_timeseries_columns(*w);
  for (const auto& c : cols) CHECK(dims_of(f, "/timeseries/" + c) == std::vector<hsize_t>{9});
  CHECK(dims_of(f, "/walls/beaker/torque_Nm") == std::vector<hsize_t>{9, 3});
  const std::string csv = slurp(r.files.csv);
  std::string header = csv.substr(0, csv.find('\n'));
  std::string joined;
  for (const auto& c : cols) joined += (joined.empty() ? "" : ",") + c;
  CHECK(header == joined);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 10);  // header + 9 rows

  // XDMF: every DataItem names an existing dataset of dem.h5 with exactly its dimensions
  const std::string xdmf = slurp(r.files.xdmf);
  const std::regex item(R"re(<DataItem Dimensions="([0-9 ]+)"[^>]*Format="HDF">([^:<]+):([^<]+)</DataItem>)re");
  std::size_t items = 0;
  for (auto it = std::sregex_iterator(xdmf.begin(), xdmf.end(), item); it != std::sregex_iterator(); ++it) {
    const std::string file = (*it)[2], path = (*it)[3];
    CHECK(file == "dem.h5");
    std::vector<hsize_t> expected;
    std::stringstream ds((*it)[1].str());
    for (hsize_t d; ds >> d;) expected.push_back(d);
    INFO(path);
    CHECK(dims_of(f, path) == expected);
    ++items;
  }
  // per snapshot: particles (geometry + 4 scalars + 2 vectors + the hook's) + walls (3)
  CHECK(items == 5 * (1 + 4 + 2 + 1 + 3));
  const std::regex time(R"re(<Time Value="([^"]+)"/>)re");
  std::vector<double> times;
  for (auto it = std::sregex_iterator(xdmf.begin(), xdmf.end(), time); it != std::sregex_iterator(); ++it)
    times.push_back(std::stod((*it)[1]));
  REQUIRE(times.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) CHECK(times[k] == Approx(static_cast<double>(10 * k) * 1e-5).epsilon(1e-12));
  CHECK(xdmf.find("CollectionType=\"Temporal\"") != std::string::npos);
  CHECK(xdmf.find("TopologyType=\"Polyvertex\"") != std::string::npos);
  // the virtual time series of the index holds the CSV's rows; the wall loads are its columns
  const io::Table& t = out.timeseries();
  for (std::size_t c = 0; c < cols.size(); ++c)
    CHECK(io::read_dataset(f.openGroup("/timeseries"), cols[c]) == t.columns[c]);
  const std::vector<double> F = io::read_dataset(f.openGroup("/walls/beaker"), "force_N");
  REQUIRE(F.size() == 3 * t.rows());
  const std::size_t c0 = io::dem_timeseries_first_wall_column + io::dem_timeseries_columns_per_wall;
  for (std::size_t row = 0; row < t.rows(); ++row)
    for (std::size_t d = 0; d < 3; ++d) CHECK(F[3 * row + d] == t.columns[c0 + d][row]);
  CHECK(io::read_string_attribute(f, "status") == "complete");
}

TEST_CASE("a run that fails before its first publication leaves no result file behind") {
  auto w = small_world();
  const fs::path dir = scratch("atomic");
  fs::path tmp;
  try {
    io::DemOutput out(dir, *w, info_for("atomic"));
    out.record(*w);
    out.snapshot(*w);
    tmp = out.temporary_h5();
    // the live part is held in memory and written under this temporary name when it is closed
    CHECK_FALSE(tmp.empty());
    w->advance(3);
    throw std::runtime_error("interrupted");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "interrupted");
  }
  CHECK_FALSE(fs::exists(tmp));
  CHECK_FALSE(fs::exists(dir / "dem.h5"));
  CHECK_FALSE(fs::exists(dir / "dem.xdmf"));
  CHECK_FALSE(fs::exists(dir / "dem_timeseries.csv"));
  CHECK(temporaries_in(dir) == 0);
}

TEST_CASE("a NaN injected into a particle stops the run and keeps the last good snapshot") {
  auto w = small_world();
  const fs::path dir = scratch("nan");
  io::DemOutput out(dir, *w, info_for("nan"));
  driver::DemRunCallbacks cb;
  const std::uint32_t victim = 1;
  cb.before_step = [&](dem::World& world) {
    if (world.step_count() == 37)
      world.particles().v[world.index_of(victim)].y() = std::numeric_limits<double>::quiet_NaN();
  };
  const driver::DemRunResult r = driver::run_dem(*w, out, {100, 10, 5}, cb);
  REQUIRE(r.faulted);
  CHECK(r.fault_step == 38);  // detected within the step that used the NaN
  CHECK(r.fault_particle_id == victim);
  CHECK(r.fault_message.find("particle " + std::to_string(victim)) != std::string::npos);
  REQUIRE(fs::exists(r.files.h5));
  REQUIRE(fs::exists(r.files.xdmf));
  REQUIRE(fs::exists(r.files.csv));
  CHECK(temporaries_in(dir) == 0);

  H5::H5File f(r.files.h5.string(), H5F_ACC_RDONLY);
  CHECK(io::read_string_attribute(f, "status") == "faulted");
  CHECK(int_attribute(f, "fault_step") == 38);
  CHECK(int_attribute(f, "fault_particle_id") == victim);
  CHECK(io::read_string_attribute(f, "fault_details").find("last contacts") != std::string::npos);
  CHECK(int_attribute(f, "snapshot_count") == 4);  // steps 0, 10, 20, 30
  CHECK(int_attribute(f, "last_good_snapshot_step") == 30);
  H5::Group last = f.openGroup("/snapshots/000003");
  CHECK(int_attribute(last, "step") == 30);
  for (double v : io::read_dataset(last, "position_m")) CHECK(std::isfinite(v));
  for (double v : io::read_dataset(last, "velocity_m_s")) CHECK(std::isfinite(v));
  // the time series holds good rows only (steps 0..35)
  const std::vector<double> steps = io::read_dataset(f.openGroup("/timeseries"), "step");
  REQUIRE(!steps.empty());
  CHECK(steps.back() == 35.0);
  for (double v : io::read_dataset(f.openGroup("/timeseries"), "E_total_J")) CHECK(std::isfinite(v));
  // the XDMF points only at the snapshots that exist
  const std::string xdmf = slurp(r.files.xdmf);
  CHECK(xdmf.find("/snapshots/000003/position_m") != std::string::npos);
  CHECK(xdmf.find("/snapshots/000004/") == std::string::npos);
}

TEST_CASE("the scene text and the run plan go through a whole scene run") {
  const io::DemScene s = io::parse_dem_scene(tiny_scene(), "tiny.toml");
  auto w = io::build_dem_world(s, 1);
  const fs::path dir = scratch("scene");
  io::DemOutputInfo info;
  info.scene_text = s.text;
  info.scene_source = s.source_name;
  info.scene_name = s.name;
  io::DemOutput out(dir, *w, info);
  const driver::DemRunPlan plan{io::steps_for(s, w->dt_s()), io::snapshot_every_steps(s, w->dt_s()),
                            io::timeseries_every_steps(s, w->dt_s())};
  CHECK(plan.steps == 10);
  CHECK(plan.snapshot_every == 1);  // default: 10 snapshots over the run
  const driver::DemRunResult r = driver::run_dem(*w, out, plan);
  REQUIRE_FALSE(r.faulted);
  H5::H5File f(r.files.h5.string(), H5F_ACC_RDONLY);
  CHECK(io::read_text(f, "scenario") == tiny_scene());
  CHECK(io::read_string_attribute(f, "scene_name") == "tiny");
  CHECK(int_attribute(f, "snapshot_count") == 11);
}
