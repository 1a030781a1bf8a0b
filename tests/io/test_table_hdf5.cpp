#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/hdf5_writer.hpp"
#include "io/table.hpp"
#include "tests/support/scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace thixodem::io;

TEST_CASE("table CSV uses round-trip precision and rejects ragged columns") {
  Table t;
  t.add_column("t_s", {0.0, 0.1});
  t.add_column("x_f", {1.0 / 3.0, 2.0});
  CHECK(to_csv(t) == "t_s,x_f\n0,0.33333333333333331\n0.10000000000000001,2\n");
  CHECK_THROWS_AS(t.add_column("bad", {1.0}), std::logic_error);
  CHECK_THROWS_AS(t.column("missing"), std::out_of_range);
}

TEST_CASE("HDF5 table and provenance round-trip") {
  const test_support::ScratchDir dir("io_table");
  const fs::path target = dir / "table.h5";
  Table t;
  t.add_column("t_s", {0.0, 1.0, 2.0});
  t.add_column("x_f", {0.1, 0.2, 0.3});
  write_atomically(target, [&](const fs::path& tmp) {
    H5::H5File f(tmp.string(), H5F_ACC_TRUNC);
    write_provenance(f, "[scenario]\nname = \"x\"\n");
    H5::Group g = f.createGroup("series");
    write_table(g, t);
  });
  H5::H5File f(target.string(), H5F_ACC_RDONLY);
  CHECK(read_text(f, "scenario") == "[scenario]\nname = \"x\"\n");
  CHECK_FALSE(read_string_attribute(f, "git_hash").empty());
  H5::Group g = f.openGroup("series");
  CHECK(read_dataset(g, "x_f") == std::vector<double>{0.1, 0.2, 0.3});
}

TEST_CASE("a text of more than 64 KiB is stored as a dataset and read back whole") {
  const test_support::ScratchDir dir("io_text");
  const fs::path target = dir / "text.h5";
  std::string text;
  for (int k = 0; k < 3000; ++k) text += "[[sphere]]\nx_mm = [" + std::to_string(k) + ", 0, 0]\n";
  REQUIRE(text.size() > 70000);
  {
    H5::H5File f(target.string(), H5F_ACC_TRUNC);
    write_provenance(f, text);
    H5::Group g = f.createGroup("g");
    write_text(g, "empty", "");
  }
  H5::H5File f(target.string(), H5F_ACC_RDONLY);
  CHECK(read_text(f, "scenario") == text);
  CHECK(read_text(f.openGroup("g"), "empty").empty());
  CHECK_THROWS(read_text(f, "g"));
}

TEST_CASE("a virtual dataset gathers rows from other files and reads NaN where a source is gone") {
  const test_support::ScratchDir dir("io_vds");
  fs::create_directories(dir / "parts");
  auto source = [&](const std::string& name, const std::vector<double>& x) {
    H5::H5File f((dir / "parts" / name).string(), H5F_ACC_TRUNC);
    H5::Group g = f.createGroup("rows");
    write_dataset(g, "x", x);
  };
  source("a.h5", {1.0, 2.0, 3.0});
  source("b.h5", {4.0, 5.0, 6.0, 99.0});  // the last row is not used
  {
    H5::H5File f((dir / "index.h5").string(), H5F_ACC_TRUNC);
    H5::Group g = f.createGroup("/series");
    write_virtual_rows(g, "x", 6, 0, {{"parts/a.h5", "/rows/x", 3, 3, 0, 0}, {"parts/b.h5", "/rows/x", 4, 3, 3, 0}});
    // into the columns of a 2-D dataset
    write_virtual_rows(g, "xy", 3, 2, {{"parts/a.h5", "/rows/x", 3, 3, 0, 0}, {"parts/b.h5", "/rows/x", 4, 3, 0, 1}});
  }
  {
    // read from another working directory: the sources are found beside the index
    H5::H5File f((dir / "index.h5").string(), H5F_ACC_RDONLY);
    CHECK(read_dataset(f.openGroup("/series"), "x") == std::vector<double>{1, 2, 3, 4, 5, 6});
    CHECK(read_dataset(f.openGroup("/series"), "xy") == std::vector<double>{1, 4, 2, 5, 3, 6});
  }
  fs::remove(dir / "parts" / "b.h5");
  {
    H5::H5File f((dir / "index.h5").string(), H5F_ACC_RDONLY);
    const std::vector<double> x = read_dataset(f.openGroup("/series"), "x");
    CHECK(x[2] == 3.0);
    CHECK(std::isnan(x[3]));
  }
}

TEST_CASE("an in-memory HDF5 file takes writes and leaves nothing on disk") {
  const fs::path cwd = fs::current_path();
  H5::H5File f = in_memory_file("thixodem_test_in_memory.h5");
  write_provenance(f, std::string(100000, 'x'));
  f.close();
  CHECK_FALSE(fs::exists(cwd / "thixodem_test_in_memory.h5"));
}
