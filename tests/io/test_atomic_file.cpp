#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "tests/support/cli_process.hpp"

namespace fs = std::filesystem;
using thixodem::io::temporary_name_for;
using thixodem::io::write_atomically;
using thixodem::io::write_text_atomically;

namespace {
fs::path scratch(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("thixodem_test_io_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
using test_support::slurp;
}  // namespace

TEST_CASE("atomic write creates the target and leaves no temporary") {
  const fs::path dir = scratch("ok");
  const fs::path target = dir / "sub" / "out.csv";
  write_text_atomically(target, "a,b\n1,2\n");
  CHECK(slurp(target) == "a,b\n1,2\n");
  CHECK_FALSE(fs::exists(temporary_name_for(target)));
  CHECK(std::distance(fs::directory_iterator(target.parent_path()), fs::directory_iterator{}) == 1);
}

TEST_CASE("a failing writer leaves the old target untouched and no temporary") {
  const fs::path dir = scratch("fail");
  const fs::path target = dir / "out.csv";
  write_text_atomically(target, "old\n");
  CHECK_THROWS_AS(write_atomically(target,
                                   [](const fs::path& tmp) {
                                     std::ofstream(tmp) << "half-written";
                                     throw std::runtime_error("simulated crash");
                                   }),
                  std::runtime_error);
  CHECK(slurp(target) == "old\n");
  CHECK_FALSE(fs::exists(temporary_name_for(target)));
}
