#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "tests/support/cli_process.hpp"
#include "tests/support/scratch_dir.hpp"

namespace fs = std::filesystem;
using thixodem::io::temporary_name_for;
using thixodem::io::write_atomically;
using thixodem::io::write_text_atomically;

namespace {
using test_support::ScratchDir;
using test_support::slurp;
}  // namespace

TEST_CASE("atomic write creates the target and leaves no temporary") {
  const ScratchDir dir("io_atomic_ok");
  const fs::path target = dir / "sub" / "out.csv";
  write_text_atomically(target, "a,b\n1,2\n");
  CHECK(slurp(target) == "a,b\n1,2\n");
  CHECK_FALSE(fs::exists(temporary_name_for(target)));
  CHECK(std::distance(fs::directory_iterator(target.parent_path()), fs::directory_iterator{}) == 1);
}

TEST_CASE("a failing writer leaves the old target untouched and no temporary") {
  const ScratchDir dir("io_atomic_fail");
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

TEST_CASE("a directory lock excludes a second holder until the first ends, also when it is killed") {
  const ScratchDir dir("io_atomic_lock");
  {
    thixodem::io::DirectoryLock first(dir, ".lock");
    CHECK_THROWS_AS(thixodem::io::DirectoryLock(dir, ".lock"), thixodem::io::DirectoryBusy);
  }
  CHECK_NOTHROW(thixodem::io::DirectoryLock(dir, ".lock"));
  // a holder that dies by SIGKILL: the kernel drops its lock
  int ready[2];
  REQUIRE(::pipe(ready) == 0);
  const pid_t child = ::fork();
  if (child == 0) {
    thixodem::io::DirectoryLock held(dir, ".lock");
    const char c = 'x';
    if (::write(ready[1], &c, 1) != 1) ::_exit(1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  REQUIRE(::read(ready[0], &c, 1) == 1);
  CHECK_THROWS_AS(thixodem::io::DirectoryLock(dir, ".lock"), thixodem::io::DirectoryBusy);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  CHECK_NOTHROW(thixodem::io::DirectoryLock(dir, ".lock"));
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST_CASE("stale temporaries of a target are removed, whoever made them, and nothing else") {
  const ScratchDir dir("io_atomic_stale");
  for (const char* n : {".out.h5.tmp.1", ".out.h5.tmp.4242", "out.h5", ".other.h5.tmp.1", ".out.h5.tmpx"})
    std::ofstream(dir / n) << "x";
  CHECK(thixodem::io::remove_stale_temporaries(dir / "out.h5") == 2);
  CHECK_FALSE(fs::exists(dir / ".out.h5.tmp.1"));
  CHECK_FALSE(fs::exists(dir / ".out.h5.tmp.4242"));
  for (const char* n : {"out.h5", ".other.h5.tmp.1", ".out.h5.tmpx"}) CHECK(fs::exists(dir / n));
}
