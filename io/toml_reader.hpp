#pragma once
// A small, reusable layer over toml++ 3.3 for reading scenario files (kinetics scenarios, DEM
// scenes) with user-grade error messages. Every problem is thrown as io::InputError naming
//   the file, the line (from the TOML node's source region), the key path ("mortar.T_C",
//   "schedule[3].duration_s") and what was expected ("a number > 0, got -5"),
// so that a user can fix the input without reading code; the command line maps InputError to
// exit status 2.
//
// Usage pattern (one TableReader per TOML table; call finish() after reading all its keys):
//
//   auto doc = io::TomlDocument::from_file(path);          // syntax errors -> InputError
//   auto root = doc.root();
//   auto mortar = root.table("mortar");                     // missing / not a table -> InputError
//   double t_i = mortar.number("t_i_min", io::NumberRange::positive());
//   double T_C = mortar.number_or("T_C", 20.0, io::NumberRange::greater_than(0.0)
//                                   .described_as("a temperature above freezing (> 0 °C)"));
//   mortar.finish();   // any key never asked for is a typo: "unknown key ... expected one of ..."
//   root.finish();
//
// Unknown-key detection: every accessor (number, optional_number, has, table, ...) registers its
// key as *known* whether or not the key is present, so calling finish() after the reader has
// asked for every key it understands reports each remaining key as unknown, with a "did you
// mean" hint (edit distance) and the sorted list of accepted keys. Keys that are read elsewhere
// can be declared with allow().
//
// Array-of-tables entries ([[schedule]]) are numbered from 1 in key paths: "schedule[1]" is the
// first entry in the file. Lines are 1-based as in every editor.
//
// A TableReader keeps its document alive (shared ownership), so readers can be stored freely.
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace thixodem::io {

// The admissible range of a number read from a file, and how to describe it to a user.
struct NumberRange {
  std::optional<double> lower;
  bool lower_inclusive = true;
  std::optional<double> upper;
  bool upper_inclusive = true;
  std::string description;  // overrides the generated text ("a number > 0") when not empty

  static NumberRange any() { return {}; }
  static NumberRange positive() { return greater_than(0.0); }     // > 0
  static NumberRange non_negative() { return at_least(0.0); }     // >= 0
  static NumberRange greater_than(double x) { return {x, false, std::nullopt, true, {}}; }
  static NumberRange at_least(double x) { return {x, true, std::nullopt, true, {}}; }
  static NumberRange less_than(double x) { return {std::nullopt, true, x, false, {}}; }
  static NumberRange at_most(double x) { return {std::nullopt, true, x, true, {}}; }
  static NumberRange closed(double lo, double hi) { return {lo, true, hi, true, {}}; }
  static NumberRange fraction() { return closed(0.0, 1.0); }     // a mass fraction, [0, 1]

  // Replaces the generated description: NumberRange::greater_than(0).described_as(
  // "a temperature above freezing (> 0 °C)").
  NumberRange described_as(std::string text) const;

  bool contains(double x) const;  // false for NaN
  std::string describe(std::string_view noun = "a number") const;  // "a number in [0, 1]"
};

class TableReader;

// A parsed TOML document: the file name used in messages, its full text (for provenance
// attributes in output files) and the table tree.
class TomlDocument {
 public:
  // Unreadable file -> InputError(file, -, -, "cannot read ..."); syntax error ->
  // InputError(file, line, -, "TOML syntax error: ...").
  static TomlDocument from_file(const std::filesystem::path& path);
  // `source_name` is what messages call the file ("<default scene>", "scenes/x.toml").
  static TomlDocument from_string(std::string text, std::string source_name);

  const std::string& source_name() const { return source_name_; }
  const std::string& text() const { return *text_; }
  TableReader root() const;

 private:
  TomlDocument() = default;
  std::string source_name_;
  std::shared_ptr<const std::string> text_;
  std::shared_ptr<const toml::table> table_;
};

// Typed, checked access to the keys of one TOML table.
class TableReader {
 public:
  // `path` is the dotted key path of this table ("" for the root, "mortar.mix", "schedule[2]");
  // `header` is how messages name it ("top level", "[mortar]", "[[schedule]] entry 2").
  TableReader(std::shared_ptr<const toml::table> owner, const toml::table& table, std::string file,
              std::string path, std::string header);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const std::string& header() const { return header_; }
  long line() const;                          // line of the table header (1 for the root)
  long line_of(std::string_view key) const;   // line of the key if present, else of the table
  std::string key_path(std::string_view key) const;  // "mortar.T_C"

  // Presence test; registers the key as known.
  bool has(std::string_view key);
  // Presence test that does NOT register the key (for diagnostics about misplaced keys).
  bool contains(std::string_view key) const;
  // Declares keys as known without reading them (for keys handled by other code).
  void allow(std::initializer_list<std::string_view> keys);

  // Numbers: TOML integers and floats are both accepted; NaN and infinities are rejected.
  double number(std::string_view key, const NumberRange& range = NumberRange::any());
  std::optional<double> optional_number(std::string_view key,
                                        const NumberRange& range = NumberRange::any());
  double number_or(std::string_view key, double fallback,
                   const NumberRange& range = NumberRange::any());

  // Integers: only TOML integers (5, not 5.0); the range is checked on the value.
  std::int64_t integer(std::string_view key, const NumberRange& range = NumberRange::any());
  std::optional<std::int64_t> optional_integer(std::string_view key,
                                               const NumberRange& range = NumberRange::any());
  std::int64_t integer_or(std::string_view key, std::int64_t fallback,
                          const NumberRange& range = NumberRange::any());

  bool boolean(std::string_view key);
  std::optional<bool> optional_boolean(std::string_view key);
  bool boolean_or(std::string_view key, bool fallback);

  // Strings; when `choices` is not empty the value must be one of them (exact match).
  std::string string(std::string_view key, const std::vector<std::string>& choices = {});
  std::optional<std::string> optional_string(std::string_view key,
                                             const std::vector<std::string>& choices = {});
  std::string string_or(std::string_view key, std::string fallback,
                        const std::vector<std::string>& choices = {});

  // Arrays of numbers, every element checked against `range`; `size` fixes the length
  // (e.g. 3 for a vector); otherwise the array must not be empty unless allow_empty.
  std::vector<double> numbers(std::string_view key, const NumberRange& range = NumberRange::any(),
                              std::optional<std::size_t> size = std::nullopt,
                              bool allow_empty = false);
  std::optional<std::vector<double>> optional_numbers(
      std::string_view key, const NumberRange& range = NumberRange::any(),
      std::optional<std::size_t> size = std::nullopt, bool allow_empty = false);

  // Sub-tables ([mortar] or mortar = { ... }).
  TableReader table(std::string_view key);
  std::optional<TableReader> optional_table(std::string_view key);

  // Arrays of tables ([[schedule]]). Required: missing or empty -> InputError
  // ("expected at least one [[schedule]] entry").
  std::vector<TableReader> tables(std::string_view key);
  std::vector<TableReader> optional_tables(std::string_view key);

  // At most one of `keys` may be present (alternatives such as duration_s / duration_min);
  // returns the one present, or nullopt. Registers all of them as known.
  std::optional<std::string> which_of(std::initializer_list<std::string_view> keys);
  // Exactly one of `keys` must be present.
  std::string exactly_one_of(std::initializer_list<std::string_view> keys);

  // Throws InputError for the first (by line) key of this table that no accessor asked for.
  void finish() const;

  // Throws InputError(file, line of key or table, key path, problem).
  [[noreturn]] void fail(std::string_view key, const std::string& problem) const;

 private:
  const toml::node* find(std::string_view key);  // registers the key as known
  [[noreturn]] void missing(std::string_view key, const std::string& expected) const;
  [[noreturn]] void wrong(std::string_view key, const toml::node& node,
                          const std::string& expected) const;
  std::string child_header(std::string_view key, std::optional<std::size_t> index) const;
  // " (found 'duraton_s' on line 7: a typo?)" when an unasked key resembles `key`, else "".
  std::string typo_hint(std::string_view key) const;

  std::shared_ptr<const toml::table> owner_;
  const toml::table* table_;
  std::string file_;
  std::string path_;
  std::string header_;
  std::set<std::string, std::less<>> known_;
};

// A short description of a TOML value for messages: `a string ("abc")`, `an integer (5)`,
// `a table`.
std::string describe_toml_value(const toml::node& node);

// Levenshtein distance (for "did you mean" hints); exposed for tests.
std::size_t edit_distance(std::string_view a, std::string_view b);

// The line of `table_path.key` ("protocol.steady", "max_window_s"; "" for the root) in a TOML
// text that was read before: the key's line when it is written there, else its table's, else 1
// (the value is a default). For checks made after reading, on values combined or on the time
// step, that still name the file, line and key.
long line_of_key(const std::string& text, const std::string& source_name, std::string_view table_path,
                 std::string_view key);

}  // namespace thixodem::io
