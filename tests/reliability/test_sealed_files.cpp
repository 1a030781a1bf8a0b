// Sealed files (io/sealed_file.hpp): every HDF5 file thixodem writes carries the SHA-256 of its
// contents in its HDF5 user block, and a file it reads back is checked against that seal before
// libhdf5 decodes it, so a damaged checkpoint or output is refused by thixodem's own check
// (exit 2, the file named), never decoded by a library whose decoders of damaged metadata read
// past their buffers (docs/RELIABILITY.md, "Sealed files").
#include <catch2/catch.hpp>

#include <H5Cpp.h>

#include <fstream>
#include <string>
#include <vector>

#include "io/dem_checkpoint.hpp"
#include "io/input_error.hpp"
#include "io/sealed_file.hpp"
#include "support.hpp"
#include "tests/support/sealed_files.hpp"

using namespace reliability_test;
namespace io = thixodem::io;

namespace {

std::vector<char> bytes_of(const fs::path& file) {
  const std::string text = test_support::slurp(file);
  return {text.begin(), text.end()};
}

void write_bytes(const fs::path& file, const std::vector<char>& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string refusal(const fs::path& file) {
  try {
    io::read_dem_checkpoint(file);
  } catch (const io::InputError& e) {
    CHECK(e.file() == file.string());
    CHECK(e.key() == "checkpoint");
    return e.problem();
  }
  return "(accepted)";
}

// a run of the cup scene with its checkpoint, once per test case
fs::path cup_run(const std::string& name) {
  const fs::path dir = scratch(name);
  { std::ofstream(dir / "scene.toml") << cup_scene(); }
  REQUIRE(run_cli("dem scene.toml -o run -q --threads 1", dir).status == 0);
  return dir;
}

}  // namespace

TEST_CASE("every HDF5 file a run writes is sealed, passes its seal, and opens in HDF5 by its path") {
  const fs::path dir = cup_run("sealed_outputs");
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "run")) {
    if (e.path().extension() != ".h5") continue;
    ++files;
    INFO(e.path());
    const std::vector<char> b = bytes_of(e.path());
    REQUIRE(b.size() > io::seal_block_bytes);
    CHECK(std::string(b.data(), 26) == "thixodem sealed HDF5 file\n");
    CHECK_FALSE(io::seal_problem(b.data(), b.size()).has_value());
    CHECK_NOTHROW(io::check_sealed_file(e.path(), "checkpoint"));
    // the seal is an HDF5 user block: HDF5 (h5dump, h5py, ParaView) reads the file as before
    CHECK(H5::H5File::isHdf5(e.path().string()));
    H5::H5File f(e.path().string(), H5F_ACC_RDONLY);
    CHECK(f.getNumObjs() > 0);
  }
  CHECK(files >= 3);  // checkpoint.h5, dem.h5 and the parts
}

TEST_CASE("a checkpoint damaged at any byte, cut short or appended to is refused by its seal, exit 2") {
  const fs::path dir = cup_run("sealed_damage");
  const fs::path ck = dir / "run" / "checkpoint.h5";
  const std::vector<char> good = bytes_of(ck);
  REQUIRE_NOTHROW(io::read_dem_checkpoint(ck));
  const fs::path bad = dir / "bad.h5";
  // one byte changed: in the seal's text, its digest, its size, its zero padding, the HDF5
  // signature, the superblock, an object header or data in the middle, the last byte
  const std::size_t n = good.size();
  const std::vector<std::pair<std::size_t, std::string>> cases = {
      {3, "not a file thixodem wrote"},
      {40, "its seal is damaged (the digest is not 64 lower-case hex digits)"},
      {104, "its seal is damaged (the size is not a decimal number)"},
      {300, "its seal is damaged (bytes after its text are not zero)"},
      {512, "its contents do not match their SHA-256 in the seal"},
      {530, "its contents do not match their SHA-256 in the seal"},
      {n / 2, "its contents do not match their SHA-256 in the seal"},
      {n - 1, "its contents do not match their SHA-256 in the seal"}};
  for (const auto& [at, expected] : cases) {
    INFO("byte " << at);
    std::vector<char> b = good;
    b[at] = static_cast<char>(b[at] == 'z' ? 'y' : 'z');
    write_bytes(bad, b);
    CHECK_THAT(refusal(bad), Catch::Contains(expected));
  }
  std::vector<char> shorter(good.begin(), good.end() - 1), longer = good;
  longer.push_back('\0');
  for (const auto& b : {shorter, longer}) {
    write_bytes(bad, b);
    CHECK_THAT(refusal(bad), Catch::Contains("it was cut short or appended to after it was written"));
  }
  write_bytes(bad, std::vector<char>(good.begin(), good.begin() + 512));
  CHECK_THAT(refusal(bad), Catch::Contains("it was cut short"));
  // the command says the same and writes nothing
  {
    std::vector<char> b = good;
    b[n / 2] ^= 1;
    write_bytes(bad, b);
    const Run r = run_cli("dem scene.toml --restart bad.h5 -q", dir);
    CHECK(r.status == 2);
    CHECK(has(r.err, "bad.h5: key 'checkpoint': its contents do not match their SHA-256 in the seal"));
    CHECK(r.out.empty());
  }
  // sealed again after the change (as only a writer of thixodem's seal can), it passes the seal
  // and the checks beneath it decide
  test_support::reseal(bad);
  CHECK_FALSE(io::seal_problem(bytes_of(bad).data(), bytes_of(bad).size()).has_value());
}

TEST_CASE("an HDF5 file without the seal (an earlier checkpoint format, another program's) is refused, naming why") {
  const fs::path dir = scratch("unsealed");
  const fs::path plain = dir / "plain.h5";
  {
    H5::H5File f(plain.string(), H5F_ACC_TRUNC);
    f.createGroup("/world");
  }
  CHECK_THAT(refusal(plain), Catch::Contains("an HDF5 file without thixodem's seal"));
  CHECK_THAT(refusal(plain), Catch::Contains("DEM checkpoint format 4"));
  // the libhdf5 faults of the checkpoint fuzzer's earlier campaigns (attribute messages decoded
  // past a damaged object header's buffer, a local heap allocated without end) come from
  // unsealed damaged files: refused before libhdf5 sees them
  for (const char* f : {"attribute-decode-heap-overflow.h5", "attribute-decode-segv.h5", "finding-hdf5-heap-22GB.h5"}) {
    const fs::path p = fs::path(THIXODEM_SOURCE_DIR) / "fuzz/corpus/fuzz_checkpoint" / f;
    INFO(p);
    REQUIRE(fs::exists(p));
    CHECK_THAT(refusal(p), Catch::Contains("without thixodem's seal") || Catch::Contains("not a file thixodem wrote"));
  }
}

TEST_CASE("a restart refuses damaged outputs beside the checkpoint (the index, a part) by their seal, exit 2") {
  const fs::path dir = cup_run("sealed_outputs_damage");
  // the run again, cut: a checkpoint to continue from, with its outputs
  REQUIRE(run_cli("dem scene.toml -o cut -q --threads 1 --steps 200", dir).status == 0);
  const auto damage = [](const fs::path& file) {
    std::vector<char> b = bytes_of(file);
    b[b.size() - 8] ^= 0x10;
    write_bytes(file, b);
  };
  fs::path part;
  for (const auto& e : fs::directory_iterator(dir / "cut" / "dem_parts"))
    if (e.path().extension() == ".h5") part = e.path();
  REQUIRE_FALSE(part.empty());
  fs::copy(dir / "cut", dir / "cut2", fs::copy_options::recursive);
  damage(dir / "cut" / "dem.h5");
  Run r = run_cli("dem scene.toml --restart cut/checkpoint.h5 -q --threads 1", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "dem.h5: key 'checkpoint': its contents do not match their SHA-256 in the seal"));
  damage(dir / "cut2" / "dem_parts" / part.filename());
  r = run_cli("dem scene.toml --restart cut2/checkpoint.h5 -q --threads 1", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, part.filename().string() + ": key 'checkpoint': its contents do not match their SHA-256"));
}

TEST_CASE("a sealed file that states a text larger than itself is refused before anything is allocated for it") {
  // found by the checkpoint fuzzer's resealed mode: a damaged text type of the scene text or an
  // attribute made HDF5's C++ API allocate its stated size (gigabytes) before reading
  for (const char* f : {"finding-sealed-text-size-huge.h5", "finding-sealed-text-size-2GB.h5"}) {
    const fs::path p = fs::path(THIXODEM_SOURCE_DIR) / "fuzz/corpus/fuzz_checkpoint" / f;
    INFO(p);
    REQUIRE(fs::exists(p));
    const std::vector<char> b = bytes_of(p);
    REQUIRE_FALSE(io::seal_problem(b.data(), b.size()).has_value());  // past the seal
    CHECK_THAT(refusal(p), Catch::Contains("bytes, more than its file holds"));
  }
}
