#include <catch2/catch.hpp>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "driver/coupled_run.hpp"
#include "tests/support/summary_json.hpp"
#include "io/input_error.hpp"
#include "io/scene_coupled.hpp"

using namespace thixodem;
namespace fs = std::filesystem;
using test_support::slurp;

namespace {
fs::path scratch(const std::string& name) {
  // the pid in the name: suites of other checkouts on the same machine run this test too
  const fs::path d = fs::temp_directory_path() / ("thixodem_coupled_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}


io::CoupledScene small_scene() {
  return io::read_coupled_scene(fs::path(THIXODEM_SOURCE_DIR) / "scenes/examples/small-viscometer.toml");
}

// summary.json without what depends on the wall clock
}  // namespace

TEST_CASE("coupled restart: a run stopped after any unit and restarted ends with the uninterrupted run's numbers, bit for bit") {
  const io::CoupledScene scene = small_scene();
  const fs::path whole = scratch("whole");
  driver::CoupledRunOptions o;
  o.dir = whole;
  const driver::CoupledRunResult a = driver::run_viscometer(scene, o);
  REQUIRE(a.finished);
  // stopped inside a level of the first test (a resumed level: its torque samples so far come
  // back from the checkpoint), and at the end of a unit of the second test
  for (int stop_after : {9, 23}) {
    const fs::path cut = scratch("cut_" + std::to_string(stop_after));
    int units = 0;
    driver::CoupledRunOptions first;
    first.dir = cut;
    first.after_unit = [&](const driver::ViscometerRow&) { return ++units < stop_after; };
    const driver::CoupledRunResult b = driver::run_viscometer(scene, first);
    REQUIRE(b.interrupted);
    REQUIRE(fs::exists(cut / "checkpoint.h5"));
    driver::CoupledRunOptions again;
    again.dir = cut;
    again.restart_from = cut;
    const driver::CoupledRunResult c = driver::run_viscometer(scene, again);
    REQUIRE(c.finished);
    INFO("stopped after unit " << stop_after);
    CHECK(test_support::summary_numbers(whole / "summary.json") == test_support::summary_numbers(cut / "summary.json"));
    CHECK(slurp(whole / "coupled.csv") == slurp(cut / "coupled.csv"));
    CHECK(slurp(whole / "dem_timeseries.csv") == slurp(cut / "dem_timeseries.csv"));
    CHECK(slurp(whole / "dem.xdmf") == slurp(cut / "dem.xdmf"));
  }
}

TEST_CASE("coupled restart: a checkpoint of another scene is refused before anything is written") {
  const io::CoupledScene scene = small_scene();
  const fs::path d = scratch("other");
  int units = 0;
  driver::CoupledRunOptions first;
  first.dir = d;
  first.after_unit = [&](const driver::ViscometerRow&) { return ++units < 2; };
  REQUIRE(driver::run_viscometer(scene, first).interrupted);
  io::CoupledScene other = io::parse_coupled_scene(scene.text + "\n# another text\n", "other.toml");
  driver::CoupledRunOptions again;
  again.dir = d;
  again.restart_from = d;
  CHECK_THROWS_AS(driver::run_viscometer(other, again), io::InputError);
}
