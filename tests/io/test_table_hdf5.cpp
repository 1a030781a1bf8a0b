#include <catch2/catch.hpp>
#include <filesystem>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/hdf5_writer.hpp"
#include "io/table.hpp"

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
  const fs::path target = fs::temp_directory_path() / "thixodem_test_io_table.h5";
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
  CHECK(read_string_attribute(f, "scenario") == "[scenario]\nname = \"x\"\n");
  CHECK_FALSE(read_string_attribute(f, "git_hash").empty());
  H5::Group g = f.openGroup("series");
  CHECK(read_dataset(g, "x_f") == std::vector<double>{0.1, 0.2, 0.3});
}
