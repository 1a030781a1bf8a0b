#include "io/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "io/input_error.hpp"

namespace thixodem::io {
namespace {

std::string format_number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string quoted_list(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) s += ", ";
    s += "\"" + items[i] + "\"";
  }
  return s;
}

// "an array of 3 numbers, each > 0"
std::string describe_number_array(const NumberRange& range, std::optional<std::size_t> size) {
  std::string s = "an array of ";
  if (size) s += std::to_string(*size) + " ";
  s += "numbers";
  const std::string each = range.describe("");  // " > 0", " in [0, 1]", "" or a custom text
  if (!each.empty()) s += ", each" + (each.front() == ' ' ? each : " " + each);
  return s;
}

long line_of_node(const toml::node& node) { return static_cast<long>(node.source().begin.line); }

}  // namespace

// ---- NumberRange -----------------------------------------------------------------------------

NumberRange NumberRange::described_as(std::string text) const {
  NumberRange r = *this;
  r.description = std::move(text);
  return r;
}

bool NumberRange::contains(double x) const {
  if (std::isnan(x)) return false;
  if (lower && (lower_inclusive ? x < *lower : x <= *lower)) return false;
  if (upper && (upper_inclusive ? x > *upper : x >= *upper)) return false;
  return true;
}

std::string NumberRange::describe(std::string_view noun) const {
  if (!description.empty()) return description;
  std::string s(noun);
  if (lower && upper) {
    s += " in " + std::string(lower_inclusive ? "[" : "(") + format_number(*lower) + ", " +
         format_number(*upper) + (upper_inclusive ? "]" : ")");
  } else if (lower) {
    s += (lower_inclusive ? " >= " : " > ") + format_number(*lower);
  } else if (upper) {
    s += (upper_inclusive ? " <= " : " < ") + format_number(*upper);
  }
  return s;
}

// ---- helpers ---------------------------------------------------------------------------------

std::string describe_toml_value(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string:
      return "a string (\"" + std::string(node.as_string()->get()) + "\")";
    case toml::node_type::integer:
      return "an integer (" + std::to_string(node.as_integer()->get()) + ")";
    case toml::node_type::floating_point:
      return "a floating-point number (" + format_number(node.as_floating_point()->get()) + ")";
    case toml::node_type::boolean:
      return std::string("a boolean (") + (node.as_boolean()->get() ? "true" : "false") + ")";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// ---- TomlDocument ----------------------------------------------------------------------------

TomlDocument TomlDocument::from_file(const std::filesystem::path& path) {
  // what a scene file must be, said before reading: a directory read as text is empty (and
  // then "misses" its first table), a device or pipe may never end
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::is_directory(status))
    throw InputError(path.string(), std::nullopt, "",
                     "is a directory: expected a scene or scenario file (TOML text), e.g. " +
                         (path / "scene.toml").string());
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw InputError(path.string(), std::nullopt, "", "is not a regular file: expected a TOML text file");
  constexpr std::uintmax_t max_bytes = std::uintmax_t{64} << 20;
  if (const auto size = std::filesystem::file_size(path, ec); !ec && size > max_bytes)
    throw InputError(path.string(), std::nullopt, "",
                     "is " + std::to_string(size) + " bytes: a scene file is at most 64 MiB of TOML text");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), std::nullopt, "", "cannot read the file (does it exist?)");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path.string(), std::nullopt, "", "error while reading the file");
  return from_string(ss.str(), path.string());
}

TomlDocument TomlDocument::from_string(std::string text, std::string source_name) {
  TomlDocument doc;
  doc.source_name_ = std::move(source_name);
  doc.text_ = std::make_shared<const std::string>(std::move(text));
  try {
    doc.table_ = std::make_shared<const toml::table>(
        toml::parse(std::string_view(*doc.text_), std::string_view(doc.source_name_)));
  } catch (const toml::parse_error& e) {
    throw InputError(doc.source_name_, static_cast<long>(e.source().begin.line), "",
                     "TOML syntax error: " + std::string(e.description()));
  }
  return doc;
}

TableReader TomlDocument::root() const {
  return TableReader(table_, *table_, source_name_, "", "top level");
}

// ---- TableReader -----------------------------------------------------------------------------

TableReader::TableReader(std::shared_ptr<const toml::table> owner, const toml::table& table,
                         std::string file, std::string path, std::string header)
    : owner_(std::move(owner)),
      table_(&table),
      file_(std::move(file)),
      path_(std::move(path)),
      header_(std::move(header)) {}

long TableReader::line() const {
  const long l = line_of_node(*table_);
  return l > 0 ? l : 1;
}

long TableReader::line_of(std::string_view key) const {
  if (const toml::node* n = table_->get(key)) {
    const long l = line_of_node(*n);
    if (l > 0) return l;
  }
  return line();
}

std::string TableReader::key_path(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void TableReader::fail(std::string_view key, const std::string& problem) const {
  throw InputError(file_, line_of(key), key_path(key), problem);
}

std::string TableReader::typo_hint(std::string_view key) const {
  std::string best;
  std::size_t best_d = 1000;
  for (auto&& [k, v] : *table_) {
    if (known_.count(k.str())) continue;
    const std::size_t d = edit_distance(k.str(), key);
    if (d < best_d) best_d = d, best = std::string(k.str());
  }
  if (best.empty() || best_d > std::max<std::size_t>(2, key.size() / 3)) return "";
  return " (found '" + best + "' on line " + std::to_string(line_of(best)) + ": a typo?)";
}

void TableReader::missing(std::string_view key, const std::string& expected) const {
  throw InputError(file_, line(), key_path(key),
                   "missing required key in " + header_ + "; expected " + expected + typo_hint(key));
}

void TableReader::wrong(std::string_view key, const toml::node& node,
                        const std::string& expected) const {
  throw InputError(file_, line_of_node(node) > 0 ? line_of_node(node) : line(), key_path(key),
                   "expected " + expected + ", got " + describe_toml_value(node));
}

const toml::node* TableReader::find(std::string_view key) {
  known_.emplace(key);
  return table_->get(key);
}

bool TableReader::has(std::string_view key) { return find(key) != nullptr; }

bool TableReader::contains(std::string_view key) const { return table_->get(key) != nullptr; }

void TableReader::allow(std::initializer_list<std::string_view> keys) {
  for (auto k : keys) known_.emplace(k);
}

// numbers

std::optional<double> TableReader::optional_number(std::string_view key, const NumberRange& range) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  double x = 0.0;
  if (const auto* i = n->as_integer()) {
    x = static_cast<double>(i->get());
  } else if (const auto* f = n->as_floating_point()) {
    x = f->get();
  } else {
    wrong(key, *n, range.describe());
  }
  if (!std::isfinite(x)) wrong(key, *n, "a finite number (" + range.describe() + ")");
  if (!range.contains(x)) wrong(key, *n, range.describe());
  return x;
}

double TableReader::number(std::string_view key, const NumberRange& range) {
  if (auto v = optional_number(key, range)) return *v;
  missing(key, range.describe());
}

double TableReader::number_or(std::string_view key, double fallback, const NumberRange& range) {
  return optional_number(key, range).value_or(fallback);
}

// integers

std::optional<std::int64_t> TableReader::optional_integer(std::string_view key,
                                                          const NumberRange& range) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  const auto* i = n->as_integer();
  if (!i) wrong(key, *n, range.describe("an integer"));
  const std::int64_t v = i->get();
  if (!range.contains(static_cast<double>(v))) wrong(key, *n, range.describe("an integer"));
  return v;
}

std::int64_t TableReader::integer(std::string_view key, const NumberRange& range) {
  if (auto v = optional_integer(key, range)) return *v;
  missing(key, range.describe("an integer"));
}

std::int64_t TableReader::integer_or(std::string_view key, std::int64_t fallback,
                                     const NumberRange& range) {
  return optional_integer(key, range).value_or(fallback);
}

// booleans

std::optional<bool> TableReader::optional_boolean(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  const auto* b = n->as_boolean();
  if (!b) wrong(key, *n, "a boolean (true or false)");
  return b->get();
}

bool TableReader::boolean(std::string_view key) {
  if (auto v = optional_boolean(key)) return *v;
  missing(key, "a boolean (true or false)");
}

bool TableReader::boolean_or(std::string_view key, bool fallback) {
  return optional_boolean(key).value_or(fallback);
}

// strings

std::optional<std::string> TableReader::optional_string(std::string_view key,
                                                        const std::vector<std::string>& choices) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  const std::string expected =
      choices.empty() ? std::string("a string") : "one of " + quoted_list(choices);
  const auto* s = n->as_string();
  if (!s) wrong(key, *n, expected);
  std::string v(s->get());
  if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end())
    wrong(key, *n, expected);
  return v;
}

std::string TableReader::string(std::string_view key, const std::vector<std::string>& choices) {
  if (auto v = optional_string(key, choices)) return *v;
  missing(key, choices.empty() ? std::string("a string") : "one of " + quoted_list(choices));
}

std::string TableReader::string_or(std::string_view key, std::string fallback,
                                   const std::vector<std::string>& choices) {
  if (auto v = optional_string(key, choices)) return *v;
  return fallback;
}

// arrays of numbers

std::optional<std::vector<double>> TableReader::optional_numbers(std::string_view key,
                                                                 const NumberRange& range,
                                                                 std::optional<std::size_t> size,
                                                                 bool allow_empty) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  const std::string expected = describe_number_array(range, size);
  const auto* arr = n->as_array();
  if (!arr) wrong(key, *n, expected);
  if (size && arr->size() != *size)
    fail(key, "expected " + expected + ", got an array of " + std::to_string(arr->size()));
  if (!size && !allow_empty && arr->empty()) fail(key, "expected " + expected + ", got an empty array");
  std::vector<double> out;
  out.reserve(arr->size());
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = *arr->get(i);
    double x = 0.0;
    if (const auto* iv = e.as_integer()) {
      x = static_cast<double>(iv->get());
    } else if (const auto* fv = e.as_floating_point()) {
      x = fv->get();
    } else {
      wrong(std::string(key) + "[" + std::to_string(i + 1) + "]", e, range.describe());
    }
    if (!std::isfinite(x) || !range.contains(x))
      wrong(std::string(key) + "[" + std::to_string(i + 1) + "]", e, range.describe());
    out.push_back(x);
  }
  return out;
}

std::vector<double> TableReader::numbers(std::string_view key, const NumberRange& range,
                                         std::optional<std::size_t> size, bool allow_empty) {
  if (auto v = optional_numbers(key, range, size, allow_empty)) return *v;
  missing(key, describe_number_array(range, size));
}

// tables

std::string TableReader::child_header(std::string_view key, std::optional<std::size_t> index) const {
  const std::string p = key_path(key);
  if (index) return "[[" + p + "]] entry " + std::to_string(*index);
  return "[" + p + "]";
}

std::optional<TableReader> TableReader::optional_table(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  const auto* t = n->as_table();
  if (!t) wrong(key, *n, "a table (" + child_header(key, std::nullopt) + ")");
  return TableReader(owner_, *t, file_, key_path(key), child_header(key, std::nullopt));
}

TableReader TableReader::table(std::string_view key) {
  if (auto t = optional_table(key)) return *t;
  missing(key, "a table " + child_header(key, std::nullopt));
}

std::vector<TableReader> TableReader::optional_tables(std::string_view key) {
  std::vector<TableReader> out;
  const toml::node* n = find(key);
  if (!n) return out;
  const std::string expected = "an array of tables ([[" + key_path(key) + "]] entries)";
  const auto* arr = n->as_array();
  if (!arr) wrong(key, *n, expected);
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = *arr->get(i);
    const std::string sub = std::string(key) + "[" + std::to_string(i + 1) + "]";
    const auto* t = e.as_table();
    if (!t) wrong(sub, e, "a table (" + expected + ")");
    out.emplace_back(owner_, *t, file_, key_path(sub), child_header(key, i + 1));
  }
  return out;
}

std::vector<TableReader> TableReader::tables(std::string_view key) {
  const bool present = table_->get(key) != nullptr;
  auto out = optional_tables(key);
  if (!present) missing(key, "at least one [[" + key_path(key) + "]] entry");
  if (out.empty())
    fail(key, "expected at least one [[" + key_path(key) + "]] entry, got an empty array");
  return out;
}

// alternatives

std::optional<std::string> TableReader::which_of(std::initializer_list<std::string_view> keys) {
  std::vector<std::string> present;
  for (auto k : keys)
    if (find(k)) present.emplace_back(k);
  if (present.size() > 1) {
    // Report the later key in the file as the conflicting one.
    std::stable_sort(present.begin(), present.end(), [&](const std::string& a, const std::string& b) {
      return line_of(a) < line_of(b);
    });
    std::string list;
    for (auto k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
    fail(present[1], "conflicts with '" + present[0] + "' in " + header_ + "; give only one of " +
                         list);
  }
  if (present.empty()) return std::nullopt;
  return present.front();
}

std::string TableReader::exactly_one_of(std::initializer_list<std::string_view> keys) {
  if (auto k = which_of(keys)) return *k;
  std::string list;
  std::string hint;
  for (auto k : keys) {
    list += (list.empty() ? "" : " or ") + std::string(k);
    if (hint.empty()) hint = typo_hint(k);
  }
  throw InputError(file_, line(), key_path(*keys.begin()),
                   "missing required key in " + header_ + "; expected one of " + list + hint);
}

// unknown keys

void TableReader::finish() const {
  const toml::key* first = nullptr;
  for (auto&& [k, v] : *table_) {
    if (known_.count(k.str())) continue;
    if (!first || k.source().begin.line < first->source().begin.line) first = &k;
  }
  if (!first) return;
  std::string list, best;
  std::size_t best_d = 1000;
  for (const auto& k : known_) {
    list += (list.empty() ? "" : ", ") + k;
    const std::size_t d = edit_distance(first->str(), k);
    if (d < best_d) best_d = d, best = k;
  }
  std::string problem = "unknown key in " + header_;
  if (!known_.empty()) {
    problem += "; expected one of: " + list;
    // A hint only for plausible typos: at most a third of the letters changed.
    if (best_d <= std::max<std::size_t>(2, first->str().size() / 3))
      problem += " (did you mean '" + best + "'?)";
  } else {
    problem += "; this table takes no keys";
  }
  const long l = first->source().begin.line > 0 ? static_cast<long>(first->source().begin.line)
                                                : line();
  throw InputError(file_, l, key_path(first->str()), problem);
}

long line_of_key(const std::string& text, const std::string& source_name, std::string_view table_path,
                 std::string_view key) {
  try {
    const TomlDocument doc = TomlDocument::from_string(text, source_name);
    TableReader t = doc.root();
    std::string_view rest = table_path;
    while (!rest.empty()) {
      const auto dot = rest.find('.');
      const std::string_view part = rest.substr(0, dot);
      rest = dot == std::string_view::npos ? std::string_view() : rest.substr(dot + 1);
      if (!t.contains(part)) return t.line();
      auto sub = t.optional_table(part);
      if (!sub) return t.line();
      t = *sub;
    }
    return t.line_of(key);
  } catch (...) {  // the text was read once already; any doubt gives line 1
    return 1;
  }
}

}  // namespace thixodem::io
