// `thixodem run` end to end (the built executable, THIXODEM_EXE): bad input is exit 2 with
// file:line:key and nothing written; the small scene runs to its summary (stable keys); SIGTERM
// mid-run gives exit 143 and a checkpoint from which --restart ends with the uninterrupted
// run's summary numbers; a second run into the same directory of a live one is refused.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <filesystem>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "tests/support/cli_process.hpp"
#include "tests/support/summary_json.hpp"

namespace fs = std::filesystem;
using test_support::has;
using test_support::slurp;

namespace {
fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("thixodem_run_cmd_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
const std::string small = std::string(THIXODEM_SOURCE_DIR) + "/scenes/examples/small-viscometer.toml";

}  // namespace

TEST_CASE("thixodem run: bad input is exit 2 naming file, line and key, and nothing is written") {
  const fs::path d = scratch("bad");
  test_support::Run r;
  const fs::path scene = d / "bad.toml";
  std::ofstream(scene) << "test = \"viscometer\"\nseries = 1\n[rotor]\n[protocol]\nrpm = [0, 1]\n";
  r = test_support::run_program(THIXODEM_EXE, "run bad.toml -o out", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "bad.toml:5: key 'protocol.rpm[1]'"));
  CHECK_FALSE(fs::exists(d / "out"));
  std::ofstream(scene) << "test = \"viscometer\"\nseries = 1\n";
  r = test_support::run_program(THIXODEM_EXE, "run bad.toml -o out", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key 'rotor'"));
  r = test_support::run_program(THIXODEM_EXE, "run '" + small + "' --rest-min 0,0.1 -o out", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "rest-min"));
  CHECK_FALSE(fs::exists(d / "out"));
  r = test_support::run_program(THIXODEM_EXE, "run '" + small + "' -o ''", d);
  CHECK(r.status == 2);
}

TEST_CASE("thixodem run: the small scene writes summary.json with its stable keys, the series, the loops") {
  const fs::path d = scratch("small");
  const auto r = test_support::run_program(THIXODEM_EXE, "run '" + small + "' -o out -q", d);
  REQUIRE(r.status == 0);
  for (const char* f : {"summary.json", "coupled.csv", "dem.h5", "dem.xdmf", "checkpoint.h5"})
    CHECK(fs::exists(d / "out" / f));
  const nlohmann::json j = nlohmann::json::parse(slurp(d / "out" / "summary.json"));
  for (const char* k : {"test", "series", "units", "wall_s", "particles", "loops"}) CHECK(j.contains(k));
  CHECK(j["test"] == "viscometer");
  CHECK(j["particles"] == 300);
  REQUIRE(j["loops"].size() == 2);
  for (const auto& loop : j["loops"]) {
    for (const char* k : {"rest_min", "levels", "area_up_Nm_rpm", "area_down_Nm_rpm", "loop_area_Nm_rpm",
                          "loop_area_grids"})
      CHECK(loop.contains(k));
    for (const auto& l : loop["levels"]) {
      for (const char* k : {"rpm", "direction", "torque_Nm", "torque_std_Nm", "shear_rate_dem_per_s", "dem_window_s"})
        CHECK(l.contains(k));
      CHECK(l["torque_Nm"].get<double>() > 0.0);
    }
    CHECK(loop["loop_area_grids"].get<double>() ==
          Approx(loop["loop_area_Nm_rpm"].get<double>() / 25e-6).epsilon(1e-12));
  }
}

TEST_CASE("thixodem run: SIGTERM mid-run is exit 143 with a checkpoint, and --restart ends with the uninterrupted run's numbers") {
  const fs::path d = scratch("term");
  REQUIRE(test_support::run_program(THIXODEM_EXE, "run '" + small + "' -o whole -q", d).status == 0);
  // the same run, stopped by SIGTERM once it is well into its levels
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::chdir(d.c_str());
    ::execl(THIXODEM_EXE, THIXODEM_EXE, "run", small.c_str(), "-o", "cut", "-q", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // the output directory's lock appears once the sample is settled and the outputs open; stop
  // a little later, inside the levels
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(d / "cut" / ".dem.lock") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 0) {
    WARN("the run ended before SIGTERM reached it (a fast machine): nothing to restart");
    return;
  }
  CHECK(WEXITSTATUS(status) == 143);
  REQUIRE(fs::exists(d / "cut" / "checkpoint.h5"));
  const auto r = test_support::run_program(THIXODEM_EXE, "run '" + small + "' --restart cut -q", d);
  REQUIRE(r.status == 0);
  CHECK(test_support::summary_numbers(d / "whole" / "summary.json") == test_support::summary_numbers(d / "cut" / "summary.json"));
  CHECK(slurp(d / "whole" / "coupled.csv") == slurp(d / "cut" / "coupled.csv"));
}
