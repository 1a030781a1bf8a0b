// Class: a full disk. Every write of a result is checked and a failure is reported by the file's
// name and the system's reason (io::WriteError; ENOSPC from /dev/full, EFBIG under a file-size
// limit, which a user can set without root: `ulimit -f`), exit 1, no crash (the HDF5 library
// never meets the failing disk: files are built in memory), nothing under a final name unless
// complete, and the temporaries a killed run left are removed by the next run in that directory.
#include <catch2/catch.hpp>

#include <H5Cpp.h>
#include <sys/resource.h>

#include <cerrno>
#include <csignal>
#include <fstream>
#include <string>

#include "io/atomic_file.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "support.hpp"

using namespace reliability_test;
namespace io = thixodem::io;

namespace {

// RLIMIT_FSIZE lowered to `bytes` for the life of the object (SIGXFSZ ignored, so that a write
// past it fails with EFBIG instead of killing the process), restored after.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    ::getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit l = old_;
    l.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &l);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  void (*old_handler_)(int) = nullptr;
};

// Every result file under its final name in `dir` opens: the HDF5 ones through the library (the
// checkpoint through its reader), the CSVs end with a whole row.
void check_final_files_open(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name.front() == '.') continue;  // the lock files
    INFO(e.path().string());
    if (e.path().extension() == ".h5") {
      CHECK(H5::H5File::isHdf5(e.path().string()));
      CHECK_NOTHROW(H5::H5File(e.path().string(), H5F_ACC_RDONLY).close());
      if (name == "checkpoint.h5") CHECK_NOTHROW(io::read_dem_checkpoint(e.path()));
    } else if (e.path().extension() == ".csv") {
      const std::string text = test_support::slurp(e.path());
      CHECK((text.empty() || text.back() == '\n'));
    }
  }
}

}  // namespace

TEST_CASE("a write to a full device names the file and ENOSPC, and an append that fails is cut back") {
  try {
    io::write_file_checked("/dev/full", "0123456789", 10);
    FAIL("no WriteError");
  } catch (const io::WriteError& e) {
    CHECK(e.code == ENOSPC);
    CHECK(has(e.what(), "/dev/full"));
    CHECK(has(e.what(), "No space left on device (ENOSPC)"));
    CHECK(has(e.what(), "free space"));
  }
  CHECK_THROWS_AS(io::append_file_checked("/dev/full", "row\n"), io::WriteError);

  // an append past a file-size limit: part of it would be written; the file keeps its length
  const fs::path dir = scratch("append");
  const fs::path csv = dir / "rows.csv";
  io::write_file_checked(csv, "a,b\n1,2\n", 8);
  {
    const FileSizeLimit limit(12);
    try {
      io::append_file_checked(csv, "3,4\n5,6\n7,8\n");
      FAIL("no WriteError");
    } catch (const io::WriteError& e) {
      CHECK(e.code == EFBIG);
      CHECK(has(e.what(), csv.string()));
    }
  }
  CHECK(test_support::slurp(csv) == "a,b\n1,2\n");
}

TEST_CASE("an HDF5 result that does not fit is never published and the library keeps working") {
  const fs::path dir = scratch("h5");
  const fs::path target = dir / "result.h5";
  const std::vector<double> big(100000, 1.5);
  {
    const FileSizeLimit limit(4096);
    CHECK_THROWS_AS(io::write_h5_atomically(target, [&](H5::H5File& f) { io::write_dataset(f, "x", big); }),
                    io::WriteError);
  }
  CHECK_FALSE(fs::exists(target));
  CHECK(temporaries_in(dir) == 0);
  // the same write once there is room: complete, readable (and the process ends without a
  // crash in the library's exit handler, which a half-flushed file once caused)
  io::write_h5_atomically(target, [&](H5::H5File& f) { io::write_dataset(f, "x", big); });
  H5::H5File f(target.string(), H5F_ACC_RDONLY);
  CHECK(io::read_dataset(f, "x") == big);
}

TEST_CASE("thixodem kinetics on a full disk: exit 1 naming the file and the reason, no crash, no result file") {
  const fs::path dir = scratch("kinetics_full");
  for (const char* blocks : {"1", "8", "20"}) {  // 512-byte blocks (sh's ulimit -f): kinetics.h5 is ~14 kB
    INFO("ulimit -f " << blocks);
    fs::remove_all(dir / "out");
    const Run r = run_cli("kinetics " + std::string(THIXODEM_SOURCE_DIR) + "/scenes/default.toml -o out -q", dir,
                           std::string("trap '' XFSZ; ulimit -f ") + blocks + ";");
    INFO(r.err);
    CHECK(r.status == 1);
    CHECK(has(r.err, "File too large (EFBIG)"));
    CHECK(has(r.err, "kinetics."));
    CHECK_FALSE(fs::exists(dir / "out" / "kinetics.h5"));
    CHECK_FALSE(fs::exists(dir / "out" / "kinetics.csv"));
    if (fs::exists(dir / "out")) CHECK(temporaries_in(dir / "out") == 0);
  }
  // with room: both written and readable
  fs::remove_all(dir / "out");
  const Run ok = run_cli("kinetics " + std::string(THIXODEM_SOURCE_DIR) + "/scenes/default.toml -o out -q", dir);
  CHECK(ok.status == 0);
  check_final_files_open(dir / "out");
}

TEST_CASE("thixodem dem on a full disk: exit 1 naming the file, every file under a final name opens") {
  const fs::path dir = scratch("dem_full");
  // a row every step: the CSV and the row files grow at every publication (to ~300 kB), the
  // snapshot parts stay small, so a limit can let the first publications through and stop a later one
  std::string scene = replaced(cup_scene(), "timeseries_interval_s = 1e-4", "timeseries_interval_s = 1e-5");
  scene = replaced(scene, "snapshot_interval_s = 1e-3", "snapshot_interval_s = 4e-3");
  { std::ofstream(dir / "scene.toml") << scene; }
  bool some_published = false;
  for (const char* blocks : {"4", "100", "160"}) {  // 512-byte blocks: 2, 50, 80 kB (the largest file, a row file, ends at ~126 kB)
    INFO("ulimit -f " << blocks);
    fs::remove_all(dir / "out");
    const Run r = run_cli("dem scene.toml -o out -q --threads 1", dir, std::string("trap '' XFSZ; ulimit -f ") + blocks + ";");
    INFO(r.err);
    CHECK(r.status == 1);
    CHECK(has(r.err, "File too large (EFBIG)"));
    CHECK(has(r.err, "out/"));
    if (!fs::exists(dir / "out")) continue;
    CHECK(temporaries_in(dir / "out") == 0);
    check_final_files_open(dir / "out");
    some_published = some_published || fs::exists(dir / "out" / "dem.h5");
  }
  CHECK(some_published);  // a limit let the first publications through and stopped a later one
}

TEST_CASE("the temporaries a killed run left are removed by the next run in the directory") {
  const fs::path dir = scratch("stale");
  { std::ofstream(dir / "scene.toml") << cup_scene(); }
  // as a run killed by kill -9 leaves them (another pid)
  fs::create_directories(dir / "kin");
  fs::create_directories(dir / "dem" / "dem_parts");
  for (const fs::path& p : {dir / "kin" / ".kinetics.h5.tmp.999999", dir / "kin" / ".kinetics.csv.tmp.999999",
                            dir / "dem" / ".dem.h5.tmp.999999", dir / "dem" / ".checkpoint.h5.tmp.999999",
                            dir / "dem" / ".dem_timeseries.csv.tmp.999999", dir / "dem" / "dem_parts" / ".part.h5.tmp.999999"})
    std::ofstream(p) << "partial";
  CHECK(run_cli("kinetics " + std::string(THIXODEM_SOURCE_DIR) + "/scenes/default.toml -o kin -q", dir).status == 0);
  CHECK(temporaries_in(dir / "kin") == 0);
  CHECK(run_cli("dem scene.toml -o dem -q --threads 1", dir).status == 0);
  CHECK(temporaries_in(dir / "dem") == 0);
}
