#include <catch2/catch.hpp>

#include "io/input_error.hpp"

using thixodem::io::InputError;

TEST_CASE("input errors name file, line, key and the expectation") {
  const InputError e("scenes/a.toml", 12, "schedule[2].duration_s", "expected a number > 0, got -1");
  CHECK(std::string(e.what()) ==
        "scenes/a.toml:12: key 'schedule[2].duration_s': expected a number > 0, got -1");
  CHECK(e.line() == 12);
  const InputError no_line("cli", std::nullopt, "--t0-min", "expected >= 0");
  CHECK(std::string(no_line.what()) == "cli: key '--t0-min': expected >= 0");
}
