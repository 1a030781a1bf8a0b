#pragma once
// Shared by the restart and append tests of tests/dem_io: the scene they run (120 spheres poured
// into a beaker around a turning rotor) and the comparison of two runs' outputs.
#include <catch2/catch.hpp>

#include <H5Cpp.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "dem_io_support.hpp"
#include "io/hdf5_writer.hpp"
#include "tests/support/cli_process.hpp"

namespace dem_io_test {

using test_support::slurp;

// 120 spheres poured into a beaker onto a rising floor around a turning rotor: 300 steps, a
// row every 10 steps, a snapshot and a checkpoint every 50.
inline std::string restart_scene(int seed = 4) {
  return R"(name = "restart"
dt_s = 2e-5
steps = 300
snapshot_interval_s = 1e-3
timeseries_interval_s = 2e-4
reorder_interval_steps = 30
seed = )" + std::to_string(seed) + R"(
thread_balance = "cost"  # so that a restart reproduces the uninterrupted run bit for bit
[output]
checkpoint_interval_s = 1e-3

[particles]
count = 120
r_min_mm = 1.0
r_max_mm = 1.4
density_kg_per_m3 = 2500
region = "annulus"
rho_min_mm = 3.05
rho_max_mm = 14.0
z_min_mm = 0.5
z_max_mm = 20.0
velocity_m_per_s = [-1.5, 0.5, -1.5]

[contact.particle]
k_n_N_per_m = 1000
k_s_N_per_m = 300
C_n = 0.3
friction = 0.4

[contact.wall]
k_n_N_per_m = 1000
k_s_N_per_m = 300
C_n = 0.3
friction = 0.5

[[walls]]
name = "floor"
kind = "plane"
point_mm = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
velocity_mm_per_s = [0.0, 0.0, 10.0]

[[walls]]
name = "beaker"
kind = "cylinder"
side = "inside"
radius_mm = 15.0
z_min_mm = -5.0
z_max_mm = 30.0

[[walls]]
name = "rotor"
kind = "cylinder"
side = "outside"
radius_mm = 3.0
z_min_mm = 1.0
z_max_mm = 25.0
bottom_cap = true
top_cap = true
rpm = 200
)";
}

inline std::vector<double> dataset(const H5::H5File& f, const std::string& path) {
  H5::DataSet ds = f.openDataSet(path);
  std::vector<double> v(static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints()));
  if (!v.empty()) ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
  return v;
}

inline double attribute(const H5::H5Object& o, const std::string& name) {
  double x = 0.0;
  o.openAttribute(name).read(H5::PredType::NATIVE_DOUBLE, &x);
  return x;
}

// dem.h5, dem.xdmf and dem_timeseries.csv of two run directories are those of the same run:
// text equality for the CSV and the XDMF; the index's time series and every snapshot's
// particle datasets bit for bit. `rows` and `snapshots`: what the run must have.
inline void require_same_outputs(const fs::path& a, const fs::path& b, std::size_t rows, hsize_t snapshots) {
  const std::string csv_a = slurp(a / "dem_timeseries.csv");
  const std::string csv_b = slurp(b / "dem_timeseries.csv");
  CHECK(static_cast<std::size_t>(std::count(csv_a.begin(), csv_a.end(), '\n')) == rows + 1);  // + header
  CHECK(csv_a == csv_b);
  CHECK(slurp(a / "dem.xdmf") == slurp(b / "dem.xdmf"));
  H5::H5File fa((a / "dem.h5").string(), H5F_ACC_RDONLY);
  H5::H5File fb((b / "dem.h5").string(), H5F_ACC_RDONLY);
  for (const char* c : {"t_s", "E_total_J", "rotor_T_axis_Nm", "floor_F_z_N"}) {
    const auto va = dataset(fa, std::string("/timeseries/") + c);
    const auto vb = dataset(fb, std::string("/timeseries/") + c);
    REQUIRE(va.size() == rows);
    REQUIRE(vb.size() == rows);
    CHECK(std::memcmp(va.data(), vb.data(), rows * sizeof(double)) == 0);
  }
  const hsize_t na = fa.openGroup("/snapshots").getNumObjs();
  REQUIRE(na == snapshots);
  REQUIRE(fb.openGroup("/snapshots").getNumObjs() == na);
  for (hsize_t k = 0; k < na; ++k) {
    char g[32];
    std::snprintf(g, sizeof g, "/snapshots/%06llu", static_cast<unsigned long long>(k));
    INFO(g);
    CHECK(attribute(fa.openGroup(g), "time_s") == attribute(fb.openGroup(g), "time_s"));
    for (const char* d : {"position_m", "velocity_m_s", "omega_rad_s", "walls/vertices_m"}) {
      const auto va = dataset(fa, std::string(g) + "/" + d);
      const auto vb = dataset(fb, std::string(g) + "/" + d);
      REQUIRE(va.size() == vb.size());
      CHECK(std::memcmp(va.data(), vb.data(), va.size() * sizeof(double)) == 0);
    }
  }
  CHECK(thixodem::io::read_string_attribute(fb, "status") == "complete");
}

}  // namespace dem_io_test
