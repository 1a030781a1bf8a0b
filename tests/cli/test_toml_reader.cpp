// io::TomlDocument / io::TableReader: typed access, ranges, unknown keys and the exact shape of
// the messages (file:line: key 'path': expectation, got what).
#include <catch2/catch.hpp>

#include <string>

#include "io/input_error.hpp"
#include "io/toml_reader.hpp"

using thixodem::io::InputError;
using thixodem::io::NumberRange;
using thixodem::io::TableReader;
using thixodem::io::TomlDocument;

namespace {
// The InputError a callable throws (fails the test when none is thrown).
template <class F>
InputError error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  FAIL("no InputError thrown");
  throw std::logic_error("unreachable");
}
bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}
}  // namespace

TEST_CASE("toml reader: typed values and integers accepted as numbers and defaults") {
  const auto doc = TomlDocument::from_string(
      "a = 3\nb = 2.5\nflag = true\nname = \"x\"\nv = [1, 2.5, 3]\n[sub]\nc = 1e-3\n", "t.toml");
  auto r = doc.root();
  CHECK(r.number("a") == 3.0);
  CHECK(r.number("b", NumberRange::positive()) == 2.5);
  CHECK(r.integer("a") == 3);
  CHECK(r.boolean("flag"));
  CHECK(r.string("name", {"x", "y"}) == "x");
  CHECK(r.number_or("missing", 7.0) == 7.0);
  CHECK_FALSE(r.optional_number("missing2").has_value());
  CHECK(r.numbers("v", NumberRange::positive(), 3) == std::vector<double>{1.0, 2.5, 3.0});
  auto sub = r.table("sub");
  CHECK(sub.number("c") == Approx(1e-3));
  CHECK(sub.header() == "[sub]");
  CHECK(sub.line() == 6);
  sub.finish();
  r.finish();  // every key was asked for: no error
}

TEST_CASE("toml reader: range violation names file and line and key path and expectation and value") {
  const auto doc = TomlDocument::from_string("\n[mortar]\n\nT_C = -5\n", "scenes/x.toml");
  auto m = doc.root().table("mortar");
  const auto e = error_of([&] {
    m.number("T_C", NumberRange::greater_than(0).described_as("a temperature above freezing (> 0 °C)"));
  });
  CHECK(e.file() == "scenes/x.toml");
  CHECK(e.line() == 4);
  CHECK(e.key() == "mortar.T_C");
  CHECK(std::string(e.what()) ==
        "scenes/x.toml:4: key 'mortar.T_C': expected a temperature above freezing (> 0 °C), got an "
        "integer (-5)");
}

TEST_CASE("toml reader: generated range descriptions") {
  CHECK(NumberRange::positive().describe() == "a number > 0");
  CHECK(NumberRange::non_negative().describe() == "a number >= 0");
  CHECK(NumberRange::fraction().describe() == "a number in [0, 1]");
  CHECK(NumberRange::less_than(3).describe("an integer") == "an integer < 3");
  CHECK_FALSE(NumberRange::positive().contains(0.0));
  CHECK(NumberRange::non_negative().contains(0.0));
  CHECK_FALSE(NumberRange::any().contains(std::nan("")));
}

TEST_CASE("toml reader: wrong type and missing required key") {
  const auto doc = TomlDocument::from_string("[s]\nx = \"ten\"\nn = 2.0\n", "f.toml");
  auto s = doc.root().table("s");
  auto e = error_of([&] { s.number("x", NumberRange::positive()); });
  CHECK(std::string(e.what()) == "f.toml:2: key 's.x': expected a number > 0, got a string (\"ten\")");
  e = error_of([&] { s.integer("n"); });
  CHECK(contains(e.what(), "f.toml:3: key 's.n': expected an integer, got a floating-point number (2)"));
  e = error_of([&] { s.number("y", NumberRange::positive()); });
  CHECK(std::string(e.what()) ==
        "f.toml:1: key 's.y': missing required key in [s]; expected a number > 0");
  e = error_of([&] { s.string("x", {"si", "paper-table"}); });
  CHECK(contains(e.what(), "expected one of \"si\", \"paper-table\", got a string (\"ten\")"));
  e = error_of([&] { doc.root().table("absent"); });
  CHECK(contains(e.what(), "key 'absent': missing required key in top level; expected a table [absent]"));
}

TEST_CASE("toml reader: unknown key (typo) is reported with its line and the accepted keys and a hint") {
  const auto doc = TomlDocument::from_string(
      "[[schedule]]\nduration_s = 1\n\n[[schedule]]\nlabel = \"b\"\nduraton_s = 30\n", "s.toml");
  auto entries = doc.root().tables("schedule");
  REQUIRE(entries.size() == 2);
  CHECK(entries[1].header() == "[[schedule]] entry 2");
  entries[0].optional_number("duration_s");
  entries[0].optional_string("label");
  entries[0].finish();
  entries[1].optional_number("duration_s");
  entries[1].optional_string("label");
  const auto e = error_of([&] { entries[1].finish(); });
  CHECK(e.line() == 6);
  CHECK(e.key() == "schedule[2].duraton_s");
  CHECK(std::string(e.what()) ==
        "s.toml:6: key 'schedule[2].duraton_s': unknown key in [[schedule]] entry 2; expected one "
        "of: duration_s, label (did you mean 'duration_s'?)");
}

TEST_CASE("toml reader: unknown key without a plausible hint and allow()") {
  const auto doc = TomlDocument::from_string("alpha = 1\nzzzzzzzz = 2\n", "u.toml");
  auto r = doc.root();
  r.number("alpha");
  const auto e = error_of([&] { r.finish(); });
  CHECK(std::string(e.what()) ==
        "u.toml:2: key 'zzzzzzzz': unknown key in top level; expected one of: alpha");
  r.allow({"zzzzzzzz"});
  CHECK_NOTHROW(r.finish());
}

TEST_CASE("toml reader: alternatives and empty arrays of tables and array elements") {
  const auto doc = TomlDocument::from_string(
      "duration_s = 3\nduration_min = 1\nschedule = []\nv = [1, -2]\nw = []\n", "a.toml");
  auto r = doc.root();
  auto e = error_of([&] { r.which_of({"duration_s", "duration_min"}); });
  CHECK(contains(e.what(), "a.toml:2: key 'duration_min': conflicts with 'duration_s'"));
  e = error_of([&] { r.exactly_one_of({"rate", "rpm"}); });
  CHECK(contains(e.what(), "a.toml:1: key 'rate': missing required key in top level; expected one of rate or rpm"));
  e = error_of([&] { r.tables("schedule"); });
  CHECK(contains(e.what(), "a.toml:3: key 'schedule': expected at least one [[schedule]] entry, got an empty array"));
  e = error_of([&] { r.numbers("v", NumberRange::positive()); });
  CHECK(contains(e.what(), "a.toml:4: key 'v[2]': expected a number > 0, got an integer (-2)"));
  e = error_of([&] { r.numbers("w", NumberRange::positive()); });
  CHECK(contains(e.what(), "key 'w': expected an array of numbers, each > 0, got an empty array"));
  e = error_of([&] { r.numbers("v", NumberRange::any(), 3); });
  CHECK(contains(e.what(), "expected an array of 3 numbers, got an array of 2"));
  e = error_of([&] { r.tables("missing"); });
  CHECK(contains(e.what(), "missing required key in top level; expected at least one [[missing]] entry"));
}

TEST_CASE("toml reader: syntax errors and unreadable files name the file and line") {
  auto e = error_of([] { TomlDocument::from_string("a = 1\nb = [1,\n", "bad.toml"); });
  CHECK(e.file() == "bad.toml");
  REQUIRE(e.line().has_value());
  CHECK(*e.line() == 2);
  CHECK(contains(e.what(), "TOML syntax error"));
  e = error_of([] { TomlDocument::from_file("/nonexistent/dir/x.toml"); });
  CHECK(std::string(e.what()) == "/nonexistent/dir/x.toml: cannot read the file (does it exist?)");
}

TEST_CASE("toml reader: non-finite numbers are rejected") {
  const auto doc = TomlDocument::from_string("x = nan\ny = inf\n", "n.toml");
  auto r = doc.root();
  CHECK_THROWS_AS(r.number("x"), InputError);
  const auto e = error_of([&] { r.number("y", NumberRange::positive()); });
  CHECK(contains(e.what(), "n.toml:2: key 'y': expected a finite number (a number > 0)"));
}

TEST_CASE("toml reader: edit distance") {
  CHECK(thixodem::io::edit_distance("duraton_s", "duration_s") == 1);
  CHECK(thixodem::io::edit_distance("", "abc") == 3);
  CHECK(thixodem::io::edit_distance("kitten", "sitting") == 3);
}
