// Class: messages that say what is wrong and what to do. An unknown command; --steps written in
// scientific notation; a non-finite or fractional option value; an empty -o; a directory given
// as a scene; a checkpoint holding NaN, refused at the restore naming the dataset and the row.
#include <catch2/catch.hpp>

#include <H5Cpp.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "io/dem_checkpoint.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "io/toml_reader.hpp"
#include "support.hpp"
#include "tests/support/sealed_files.hpp"

using namespace reliability_test;
namespace io = thixodem::io;

TEST_CASE("an unknown command is named, with the commands there are, exit 2") {
  const fs::path dir = scratch("unknown");
  Run r = run_cli("kinetcs", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "unknown command 'kinetcs'"));
  CHECK(has(r.err, "kinetics, verify, dem, run, calibrate, bench"));
  CHECK_FALSE(has(r.err, "A subcommand is required"));
  r = run_cli("bench dme", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "unknown command 'dme' after 'bench'"));
  CHECK(has(r.err, "dem"));
}

TEST_CASE("dem options: --steps 1e3 is 1000 steps, a fraction or non-finite value says what it got") {
  const fs::path dir = scratch("options");
  { std::ofstream(dir / "scene.toml") << cup_scene(); }
  Run r = run_cli("dem scene.toml -o a --threads 1 --steps 1e3", dir);
  INFO(r.out << r.err);
  CHECK(r.status == 0);
  CHECK(has(r.out, "run: 1000 steps"));
  r = run_cli("dem scene.toml -o b --steps 2.5", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "--steps"));
  CHECK(has(r.err, "whole number of time steps in [1, 1e12], got 2.5"));
  r = run_cli("dem scene.toml -o b --steps 1e13", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "got 10000000000000"));
  for (const char* bad : {"nan", "inf", "-1"}) {
    INFO(bad);
    r = run_cli(std::string("dem scene.toml -o b --checkpoint-interval-s ") + bad, dir);
    CHECK(r.status == 2);
    CHECK(has(r.err, "--checkpoint-interval-s"));
    CHECK(has(r.err, "finite"));
    CHECK(has(r.err, std::string("got ") + bad));
  }
  CHECK_FALSE(fs::exists(dir / "b"));
}

TEST_CASE("an empty -o is refused by every command that writes, naming what to do instead") {
  const fs::path dir = scratch("empty_o");
  { std::ofstream(dir / "scene.toml") << cup_scene(); }
  for (const std::string cmd : {"dem scene.toml -o ''", "kinetics -o ''", "run -o ''"}) {
    INFO(cmd);
    const Run r = run_cli(cmd, dir);
    CHECK(r.status == 2);
    CHECK(has(r.err, "empty"));
  }
  CHECK_FALSE(fs::exists(dir / "out"));
}

TEST_CASE("a directory given as a scene or scenario is named as a directory, not as a missing table") {
  const fs::path dir = scratch("dir_scene");
  fs::create_directories(dir / "scenes");
  for (const std::string cmd : {"kinetics scenes", "dem scenes", "run scenes"}) {
    INFO(cmd);
    const Run r = run_cli(cmd, dir);
    CHECK(r.status == 2);
    CHECK((has(r.err, "is a directory") || has(r.err, "is actually a directory")));
    CHECK_FALSE(has(r.err, "mortar"));
  }
  CHECK_THROWS_WITH(io::TomlDocument::from_file(dir / "scenes"), Catch::Contains("is a directory"));
}

TEST_CASE("a checkpoint holding NaN or inf is refused at the restore, naming the dataset and the row") {
  const fs::path dir = scratch("nan_checkpoint");
  { std::ofstream(dir / "scene.toml") << cup_scene(); }
  REQUIRE(run_cli("dem scene.toml -o run -q --threads 1", dir).status == 0);
  const fs::path ck = dir / "run" / "checkpoint.h5";
  REQUIRE_NOTHROW(io::read_dem_checkpoint(ck));
  const std::string dataset = "/world/particles/omega_rad_s";
  const auto poke = [&](double value) {
    {
      H5::H5File f(ck.string(), H5F_ACC_RDWR);
      H5::DataSet ds = f.openDataSet(dataset);
      hsize_t dims[2] = {0, 0};
      ds.getSpace().getSimpleExtentDims(dims);
      std::vector<double> v(dims[0] * dims[1]);
      ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
      v[3 * 6 + 2] = value;  // row 7
      ds.write(v.data(), H5::PredType::NATIVE_DOUBLE);
    }  // closed: the file holds the change
    test_support::reseal(ck);  // past the seal, to the check of the values
  };

  poke(std::numeric_limits<double>::quiet_NaN());
  CHECK_THROWS_WITH(io::read_dem_checkpoint(ck), Catch::Contains(dataset + " holds NaN at row 7"));
  const Run r = run_cli("dem scene.toml --restart run/checkpoint.h5 -q", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "NaN"));
  poke(std::numeric_limits<double>::infinity());
  CHECK_THROWS_WITH(io::read_dem_checkpoint(ck), Catch::Contains(dataset + " holds +inf at row 7"));
}

TEST_CASE("a setup error that quotes a wall name of 300 kB is placed at its lines, not a stack overflow") {
  // the messages were matched with std::regex, whose libstdc++ matcher recurses once per
  // character: a long wall name (found by fuzz_dem_scene under ASan at 6.5 kB) overflowed the
  // stack, and in a Release build at 300 kB (exit 139)
  const fs::path dir = scratch("long_wall_name");
  const std::string name(300000, 'w');
  std::string scene = replaced(cup_scene(), "name = \"cup\"\nkind = \"cylinder\"", "name = \"" + name + "\"\nkind = \"cylinder\"");
  scene = replaced(scene, "x_mm = [0.0, 0.0, 20.0]", "x_mm = [30.0, 0.0, 20.0]");  // outside the cup
  { std::ofstream(dir / "scene.toml") << scene; }
  const Run r = run_cli("dem scene.toml -o run -q --threads 1", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "scene.toml:" + std::to_string(line_of(scene, "[[sphere]]")) + ": key 'sphere[1]': particle 40"));
  CHECK(has(r.err, "is outside wall '" + name + "'"));
  CHECK(has(r.err, "' is walls[2], line " + std::to_string(line_of(scene, "name = \"" + name) - 1)));  // its [[walls]] line
  CHECK(r.out.empty());
}
