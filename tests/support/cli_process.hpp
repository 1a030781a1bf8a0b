#pragma once
// Shared by the end-to-end tests of the built `thixodem` (tests/cli, tests/dem_io) and the file
// writer tests: read a file whole, run the executable in a directory with stdout and stderr
// captured, look for a part of a message.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

namespace test_support {

namespace fs = std::filesystem;

// The whole file as bytes; std::runtime_error if it cannot be opened (a missing output must fail
// the test that reads it, not compare as an empty text).
inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return {std::istreambuf_iterator<char>(in), {}};
}

inline bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

struct Run {
  int status = -1;  // exit status; -1 when killed by a signal
  std::string out, err;
};

// Runs `EXE ARGS` in `cwd` (through the shell: ARGS may hold quotes and environment settings
// are given in `env`, e.g. "OMP_WAIT_POLICY=passive"); stdout and stderr go through files in a
// sibling directory, so that nothing lands in `cwd` but what the program writes.
inline Run run_program(const std::string& exe, const std::string& args, const fs::path& cwd,
                       const std::string& env = "") {
  const fs::path io = cwd.parent_path() / (cwd.filename().string() + ".io");
  fs::create_directories(io);
  const std::string cmd = "cd '" + cwd.string() + "' && " + (env.empty() ? "" : env + " ") + "'" +
                          exe + "' " + args + " >'" + (io / "out").string() + "' 2>'" +
                          (io / "err").string() + "'";
  const int rc = std::system(cmd.c_str());
  Run r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(io / "out");
  r.err = slurp(io / "err");
  fs::remove_all(io);
  return r;
}

}  // namespace test_support
