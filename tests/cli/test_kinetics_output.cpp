// io::write_kinetics_outputs: the CSV columns, the HDF5 layout and provenance, and that a
// failure leaves neither file behind.
#include <catch2/catch.hpp>

#include <H5Cpp.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include "io/hdf5_writer.hpp"
#include "io/kinetics_output.hpp"
#include "thixodem_version.hpp"
#include "tests/support/cli_process.hpp"

namespace fs = std::filesystem;
using thixodem::io::KineticsRunInfo;
using thixodem::io::KineticsSeries;

namespace {
fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("thixodem_test_cli_out_" + name + "_" +
                                                 std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}
using test_support::slurp;
KineticsSeries two_rows() {
  KineticsSeries s;
  s.t_s = {0.0, 300.0};
  s.x_h = {0.0, 0.25};
  s.x_d = {1.0, 0.25};
  s.x_f = {0.0, 0.5};
  s.k_nt_N_per_m = {1000.0, 2983.0};
  s.k_st_N_per_m = {400.0, 1052.5};
  s.shear_rate_per_s = {0.0, 0.0};
  s.n_clumped = {0, 1};
  s.n_flocculated = {0, 2};
  s.n_dispersed = {4, 1};
  s.segment = {0, 1};
  return s;
}
thixodem::kinetics::Schedule one_rest() {
  thixodem::kinetics::Schedule sch;
  thixodem::kinetics::Segment seg;
  seg.label = "rest";
  seg.duration_s = 300.0;
  sch.segments.push_back(seg);
  return sch;
}
}  // namespace

TEST_CASE("kinetics output: CSV columns and HDF5 datasets with version and git hash and scenario text") {
  const fs::path dir = scratch("ok");
  KineticsRunInfo info;
  info.scenario_text = "series = 1\n# scenario text\n";
  info.scenario_source = "x.toml";
  info.units = "si";
  info.N_star = 4;
  const auto paths = thixodem::io::write_kinetics_outputs(dir, two_rows(), one_rest(), info);
  REQUIRE(paths.size() == 2);
  const std::string csv = slurp(dir / "kinetics.csv");
  CHECK(csv.rfind("t_s,t_min,segment,shear_rate_per_s,x_h,x_d,x_f,k_nt_N_per_m,k_st_N_per_m,"
                  "n_clumped,n_flocculated,n_dispersed\n", 0) == 0);
  CHECK(csv.find("\n300,5,1,0,0.25,0.25,0.5,2983,1052.5,1,2,1\n") != std::string::npos);

  H5::H5File f((dir / "kinetics.h5").string(), H5F_ACC_RDONLY);
  CHECK(thixodem::io::read_text(f, "scenario") == info.scenario_text);
  CHECK(thixodem::io::read_string_attribute(f, "thixodem_version") == thixodem::version);
  CHECK(thixodem::io::read_string_attribute(f, "git_hash") == thixodem::git_hash);
  H5::Group ts = f.openGroup("/timeseries");
  CHECK(thixodem::io::read_dataset(ts, "x_f") == std::vector<double>{0.0, 0.5});
  CHECK(thixodem::io::read_dataset(ts, "t_min") == std::vector<double>{0.0, 5.0});
  H5::Group seg = f.openGroup("/segments");
  CHECK(thixodem::io::read_dataset(seg, "t_end_s") == std::vector<double>{300.0});
  CHECK(thixodem::io::read_text(seg, "labels") == "rest");
  // nothing else in the directory (no temporaries)
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  CHECK(n == 2);
  fs::remove_all(dir);
}

TEST_CASE("kinetics output: a failure while writing leaves no result file and no temporary") {
  const fs::path dir = scratch("fail");
  fs::create_directories(dir / "kinetics.h5" / "blocker");  // the HDF5 rename must fail
  KineticsRunInfo info;
  CHECK_THROWS(thixodem::io::write_kinetics_outputs(dir, two_rows(), one_rest(), info));
  CHECK_FALSE(fs::exists(dir / "kinetics.csv"));
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  CHECK(n == 1);  // only the blocking directory
  fs::remove_all(dir);
}

TEST_CASE("kinetics output: columns of different lengths are a programming error") {
  KineticsSeries s = two_rows();
  s.x_f.pop_back();
  CHECK_THROWS_AS(thixodem::io::kinetics_table(s), std::logic_error);
}

TEST_CASE("kinetics output: a non-finite value is never written; nothing is") {
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const fs::path dir = scratch("nonfinite");
    KineticsSeries s = two_rows();
    s.x_f[1] = bad;
    KineticsRunInfo info;
    try {
      thixodem::io::write_kinetics_outputs(dir, s, one_rest(), info);
      FAIL("a non-finite x_f was written");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("kinetics output: x_f in row 2 is not finite; nothing written") == 0);
    }
    CHECK_FALSE(fs::exists(dir / "kinetics.csv"));
    CHECK_FALSE(fs::exists(dir / "kinetics.h5"));
    fs::remove_all(dir);
  }
}
