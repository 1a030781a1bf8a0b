// The coupled scene's numerical domain (io/scene_coupled_domain.hpp): values that pass each key's
// own range but would take the kinetics past their verified domain, wrap a step count or run
// without end are refused before the run starts, naming the file, the line, the key and the
// limit; the bundled scenes lie inside it.
#include <catch2/catch.hpp>

#include <fstream>
#include <string>

#include "io/input_error.hpp"
#include "io/scene_coupled.hpp"
#include "io/scene_coupled_domain.hpp"
#include "support.hpp"

using namespace reliability_test;
namespace io = thixodem::io;

namespace {

std::string small_scene() {
  return test_support::slurp(fs::path(THIXODEM_SOURCE_DIR) / "scenes" / "examples" / "small-viscometer.toml");
}

// The InputError of check_coupled_domain (or, with dt, check_coupled_steps) for `text`.
io::InputError domain_error(const std::string& text, double dt = 0.0) {
  const io::CoupledScene s = io::parse_coupled_scene(text, "scene.toml");
  try {
    io::check_coupled_domain(s);
    if (dt > 0.0) io::check_coupled_steps(s, dt);
  } catch (const io::InputError& e) {
    return e;
  }
  FAIL("no InputError");
  throw;
}

void check(const io::InputError& e, long line, const std::string& key, const std::string& part) {
  INFO(e.what());
  CHECK(e.line() == line);
  CHECK(e.key() == key);
  CHECK(has(e.what(), part));
}

}  // namespace

TEST_CASE("the bundled coupled scenes lie inside the coupled numerical domain") {
  for (const char* f : {"scenes/demo-viscometer.toml", "scenes/examples/small-viscometer.toml",
                        "scenes/paper/viscometer-series1.toml", "scenes/paper/viscometer-series2.toml",
                        "scenes/paper/viscometer-series3.toml"}) {
    INFO(f);
    const io::CoupledScene s = io::read_coupled_scene(fs::path(THIXODEM_SOURCE_DIR) / f);
    CHECK_NOTHROW(io::check_coupled_domain(s));
    CHECK_NOTHROW(io::check_coupled_steps(s, 1e-6));  // Table 3's stiff walls: dt ~1 us
  }
}

TEST_CASE("a coupled scene past the kinetics' time domain is refused at its key with the limit") {
  const std::string good = small_scene();
  // 3 levels of 1e300 s: the level key itself
  // (one test time: two would overlap, which the reader refuses first)
  check(domain_error(replaced(replaced(good, "level_duration_s = 5", "level_duration_s = 1e300"), "rest_min = [0, 10]",
                              "rest_min = [0]")),
        line_of(good, "level_duration_s"), "protocol.level_duration_s", "3.33333e+06 s per level");
  // a test time whose test would end past 1e7 s after mixing
  check(domain_error(replaced(good, "rest_min = [0, 10]", "rest_min = [0, 2e5]")), line_of(good, "rest_min"),
        "rest_min", "1e+07 s after mixing");
}

TEST_CASE("coupled DEM times and rotor speeds beyond the domain are refused before the run") {
  const std::string good = small_scene();
  check(domain_error(replaced(good, "macro_step_s = 0.02", "macro_step_s = 1e300")), line_of(good, "macro_step_s"),
        "coupling.macro_step_s", "at most 10000 s");
  check(domain_error(replaced(good, "max_window_s = 0.15", "max_window_s = 1e300")), line_of(good, "max_window_s"),
        "protocol.steady.max_window_s", "at most 10000 s");
  check(domain_error(replaced(good, "max_s = 1.0", "max_s = 1e300")), line_of(good, "max_s = 1.0"), "settle.max_s",
        "at most 10000 s");
  check(domain_error(replaced(good, "rpm = [5, 10]", "rpm = [5, 1e300]")), line_of(good, "rpm = [5, 10]"),
        "protocol.rpm", "at most 1000 rpm");
}

TEST_CASE("coupled step counts that a time step makes too large are refused once dt is known") {
  const std::string good = small_scene();
  // 0.02 s per macro step at dt = 1e-12 s: 2e10 steps per macro step
  check(domain_error(good, 1e-12), line_of(good, "macro_step_s"), "coupling.macro_step_s", "at most 1e+09 DEM steps");
  // a macro step that fits, but a run of 1 s settling + 2 tests x 3 levels x 1e4 s at dt = 1e-8 s
  const std::string long_windows = replaced(good, "max_window_s = 0.15", "max_window_s = 1e4");
  check(domain_error(long_windows, 1e-8), line_of(good, "max_window_s"), "protocol.steady.max_window_s",
        "more than 1e+12");
  CHECK_NOTHROW(io::check_coupled_steps(io::parse_coupled_scene(good, "scene.toml"), 8e-6));
}

TEST_CASE("thixodem run refuses a scene outside the coupled domain with exit 2 before anything is written") {
  const fs::path dir = scratch("run_domain");
  {
    std::ofstream(dir / "scene.toml") << replaced(small_scene(), "macro_step_s = 0.02", "macro_step_s = 1e300");
  }
  const Run r = run_cli("run scene.toml -o out -q", dir);
  CHECK(r.status == 2);
  CHECK(has(r.err, "coupling.macro_step_s"));
  CHECK(has(r.err, "at most 10000 s"));
  CHECK_FALSE(fs::exists(dir / "out" / "coupled.csv"));
  CHECK_FALSE(fs::exists(dir / "out" / "dem.h5"));
}
