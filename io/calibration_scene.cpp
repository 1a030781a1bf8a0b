#include "io/calibration_scene.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include "io/input_error.hpp"
#include "io/toml_reader.hpp"

namespace thixodem::io {
namespace fs = std::filesystem;
namespace {

bool bare_key_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

std::string parent_text(const ScenePath& p) {
  std::string s;
  for (std::size_t i = 0; i + 1 < p.parts.size(); ++i) {
    if (p.parts[i].key.empty()) {
      s += "[" + std::to_string(p.parts[i].index + 1) + "]";
    } else {
      if (!s.empty()) s += ".";
      s += p.parts[i].key;
    }
  }
  return s;
}

std::optional<double> number_of(const toml::node* n) {
  if (!n) return std::nullopt;
  if (const auto* i = n->as_integer()) return static_cast<double>(i->get());
  if (const auto* f = n->as_floating_point()) return f->get();
  return std::nullopt;
}

// A number as a TOML float: the shortest text, with ".0" when it would read as an integer.
std::string float_text(double x) {
  std::string s = shortest_number_text(x);
  if (s.find_first_of(".eEni") == std::string::npos) s += ".0";
  return s;
}

// Byte offset of the 1-based code-point column `col` in `line` (toml++ counts code points).
std::size_t byte_of_column(const std::string& line, std::size_t col) {
  std::size_t cp = 1, i = 0;
  while (i < line.size() && cp < col) {
    const auto c = static_cast<unsigned char>(line[i]);
    i += c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : 4;
    ++cp;
  }
  return std::min(i, line.size());
}

std::vector<std::string> split_lines(const std::string& text, bool& final_newline) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  final_newline = !text.empty() && text.back() == '\n';
  return lines;
}

}  // namespace

// ---- paths and edits ---------------------------------------------------------------------------

ScenePath parse_scene_path(const std::string& text) {
  ScenePath p;
  p.text = text;
  std::size_t i = 0;
  if (text.empty()) throw std::invalid_argument("an empty key path");
  while (i < text.size()) {
    std::size_t j = i;
    while (j < text.size() && bare_key_char(text[j])) ++j;
    if (j == i) throw std::invalid_argument("'" + text + "' is not a key path (expected keys such as "
                                            "\"contact.particle.k_n_N_per_m\" or \"schedule[2].duration_s\")");
    p.parts.push_back({text.substr(i, j - i), 0});
    i = j;
    while (i < text.size() && text[i] == '[') {
      const std::size_t close = text.find(']', i);
      if (close == std::string::npos) throw std::invalid_argument("'" + text + "': a '[' without ']'");
      const std::string digits = text.substr(i + 1, close - i - 1);
      std::size_t index = 0;
      const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
      if (ec != std::errc{} || ptr != digits.data() + digits.size() || index < 1)
        throw std::invalid_argument("'" + text + "': an array index is a whole number from 1, got '" + digits + "'");
      p.parts.push_back({"", index - 1});
      i = close + 1;
    }
    if (i < text.size()) {
      if (text[i] != '.' || i + 1 == text.size())
        throw std::invalid_argument("'" + text + "' is not a key path (keys are joined by '.')");
      ++i;
    }
  }
  return p;
}

std::shared_ptr<const toml::node> clone_toml_node(const toml::node& node) {
  return node.visit([](const auto& n) -> std::shared_ptr<const toml::node> {
    return std::make_shared<std::decay_t<decltype(n)>>(n);
  });
}

SceneEdit number_edit(std::string path, double value) {
  return {std::move(path), std::make_shared<toml::value<double>>(value)};
}

const toml::node* find_scene_value(const toml::table& root, const ScenePath& path) {
  const toml::node* at = &root;
  for (const auto& part : path.parts) {
    if (part.key.empty()) {
      const auto* arr = at->as_array();
      if (!arr || part.index >= arr->size()) return nullptr;
      at = arr->get(part.index);
    } else {
      const auto* t = at->as_table();
      if (!t) return nullptr;
      at = t->get(part.key);
    }
    if (!at) return nullptr;
  }
  return at;
}

void apply_scene_edits(toml::table& root, const std::vector<SceneEdit>& edits) {
  for (const SceneEdit& e : edits) {
    const ScenePath path = parse_scene_path(e.path);
    toml::node* at = &root;
    for (std::size_t i = 0; i < path.parts.size(); ++i) {
      const auto& part = path.parts[i];
      const bool last = i + 1 == path.parts.size();
      if (part.key.empty()) {
        auto* arr = at->as_array();
        if (!arr || part.index >= arr->size())
          throw std::invalid_argument("'" + e.path + "': the scene has no element " +
                                      std::to_string(part.index + 1) + " there");
        if (last) {
          e.value->visit([&](const auto& v) { arr->replace(arr->cbegin() + static_cast<std::ptrdiff_t>(part.index), v); });
          break;
        }
        at = arr->get(part.index);
      } else {
        auto* t = at->as_table();
        if (!t) throw std::invalid_argument("'" + e.path + "': '" + part.key + "' is not inside a table of the scene");
        if (last) {
          e.value->visit([&](const auto& v) { t->insert_or_assign(part.key, v); });
          break;
        }
        if (!t->contains(part.key)) t->insert(part.key, toml::table{});
        at = t->get(part.key);
      }
    }
  }
}

std::string edit_scene_text(const std::string& text, const std::vector<SceneEdit>& edits) {
  toml::table root;
  try {
    root = toml::parse(text);
  } catch (const toml::parse_error& err) {
    throw std::invalid_argument(std::string("the scene is not TOML: ") + std::string(err.description()));
  }
  apply_scene_edits(root, edits);
  std::ostringstream os;
  os << root << "\n";
  return os.str();
}

std::string shortest_number_text(double x) {
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, x);
  return std::string(b, r.ptr);
}

// ---- the calibrated scene: the original text with values replaced and marked -------------------

std::string mark_scene_values(const std::string& original, const std::vector<MarkedValue>& values,
                              const std::string& note) {
  toml::table orig;
  try {
    orig = toml::parse(original);
  } catch (const toml::parse_error& err) {
    throw std::invalid_argument(std::string("the scene is not TOML: ") + std::string(err.description()));
  }
  bool final_newline = false;
  std::vector<std::string> lines = split_lines(original, final_newline);

  struct Replace { std::size_t begin, end; std::string text, old_text, key; };
  std::map<std::size_t, std::vector<Replace>> by_line;           // 0-based line -> replacements
  std::map<std::size_t, std::vector<std::string>, std::greater<>> inserts;  // insert before line
  std::map<std::string, std::vector<std::string>> new_tables;     // appended "[path]" tables

  for (const MarkedValue& mv : values) {
    const ScenePath path = parse_scene_path(mv.path);
    const std::string leaf = path.parts.back().key;
    const toml::node* node = find_scene_value(orig, path);
    if (node) {
      if (!number_of(node))
        throw std::invalid_argument("'" + mv.path + "' is " + describe_toml_value(*node) + ", not a number");
      const auto& src = node->source();
      if (src.begin.line == 0 || src.begin.line != src.end.line)
        throw std::invalid_argument("'" + mv.path + "' does not stand on one line of the scene");
      const std::size_t li = src.begin.line - 1;
      const std::string& line = lines.at(li);
      const std::size_t b = byte_of_column(line, src.begin.column);
      const std::size_t e = byte_of_column(line, src.end.column);
      const std::string old_text = line.substr(b, e - b);
      // the located text must be the value itself
      std::optional<double> reread;
      try {
        reread = number_of(toml::parse("v = " + old_text).get("v"));
      } catch (const toml::parse_error&) {
      }
      if (!reread || *reread != *number_of(node))
        throw std::invalid_argument("'" + mv.path + "': its value could not be located on line " +
                                    std::to_string(li + 1) + " of the scene");
      by_line[li].push_back({b, e, float_text(mv.value), old_text, leaf});
      continue;
    }
    // not set in the scene: added to its table
    for (std::size_t i = 0; i + 1 < path.parts.size(); ++i)
      if (path.parts[i].key.empty())
        throw std::invalid_argument("'" + mv.path + "' is not set in the scene, and a missing array element cannot be added");
    const std::string line_text = leaf + " = " + float_text(mv.value) + "  # " + note + ": not set before";
    const std::string parent = parent_text(path);
    if (parent.empty()) {
      std::size_t at = 0;  // after the leading comment block: top-level keys may stand anywhere before the first table
      while (at < lines.size() && (lines[at].empty() || lines[at].front() == '#')) ++at;
      inserts[at].push_back(line_text);
      continue;
    }
    ScenePath parent_path = path;
    parent_path.parts.pop_back();
    const toml::node* ptable = find_scene_value(orig, parent_path);
    if (!ptable) {
      new_tables[parent].push_back(line_text);
      continue;
    }
    const auto* t = ptable->as_table();
    if (!t) throw std::invalid_argument("'" + mv.path + "': '" + parent + "' is not a table in the scene");
    if (t->is_inline() || t->source().begin.line == 0)
      throw std::invalid_argument("'" + mv.path + "' is not set in the scene and its table '" + parent +
                                  "' has no [header] line to add it under; write the key into the scene");
    inserts[t->source().begin.line].push_back(line_text);  // after the header line (0-based: header + 1 - 1)
  }

  for (auto& [li, reps] : by_line) {
    std::string& line = lines[li];
    std::sort(reps.begin(), reps.end(), [](const Replace& a, const Replace& b) { return a.begin > b.begin; });
    const std::size_t value_end = reps.front().end;
    std::string comment;
    const std::size_t hash = line.find('#', value_end);
    std::string own_comment;
    if (hash != std::string::npos) {
      own_comment = line.substr(hash + 1);
      while (!own_comment.empty() && own_comment.front() == ' ') own_comment.erase(0, 1);
      line.erase(hash);
      while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.pop_back();
    }
    std::string was;
    for (auto it = reps.rbegin(); it != reps.rend(); ++it) {
      if (!was.empty()) was += ", ";
      was += reps.size() > 1 ? it->key + " was " + it->old_text : "was " + it->old_text;
    }
    for (const Replace& r : reps) line.replace(r.begin, r.end - r.begin, r.text);
    line += "  # " + note + ": " + was;
    if (!own_comment.empty()) line += "; " + own_comment;
  }
  for (const auto& [at, add] : inserts) lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(at), add.begin(), add.end());

  std::string out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    out += lines[i];
    if (i + 1 < lines.size() || final_newline) out += "\n";
  }
  for (const auto& [table, add] : new_tables) {
    out += "\n[" + table + "]\n";
    for (const auto& l : add) out += l + "\n";
  }

  // the check: the marked text reads as the original with the values set, nothing else changed
  std::vector<SceneEdit> edits;
  for (const MarkedValue& mv : values) edits.push_back(number_edit(mv.path, mv.value));
  toml::table expected = orig;
  apply_scene_edits(expected, edits);
  toml::table got;
  try {
    got = toml::parse(out);
  } catch (const toml::parse_error& err) {
    throw std::logic_error(std::string("the marked scene is not TOML: ") + std::string(err.description()));
  }
  if (!(got == expected)) throw std::logic_error("the marked scene does not read as the original with the calibrated values");
  return out;
}

// ---- the calibration file ------------------------------------------------------------------------

const char* to_string(OptimiserMethod m) {
  return m == OptimiserMethod::bobyqa ? "bobyqa" : "neldermead";
}

std::vector<std::string> free_keys(const FreeParameter& p) {
  std::vector<std::string> keys{p.key};
  keys.insert(keys.end(), p.also.begin(), p.also.end());
  return keys;
}

CalibrationSpec read_calibration(const fs::path& file) {
  const TomlDocument doc = TomlDocument::from_file(file);  // unreadable / syntax -> InputError
  return parse_calibration(doc.text(), file.string(), file.has_parent_path() ? file.parent_path() : fs::path("."));
}

CalibrationSpec parse_calibration(std::string text, std::string source_name, const fs::path& base_dir) {
  const TomlDocument doc = TomlDocument::from_string(text, source_name);
  const toml::table raw = toml::parse(text);  // for the raw values of [[condition]] set (parsed above: valid)
  CalibrationSpec spec;
  spec.source_name = source_name;
  spec.text = std::move(text);
  TableReader root = doc.root();

  const std::string base = root.string("base_scene");
  if (base.empty()) root.fail("base_scene", "expected the path of a scene file, got an empty string");
  spec.base_scene_file = fs::path(base).is_absolute() ? fs::path(base) : base_dir / base;
  spec.base_scene_source = spec.base_scene_file.lexically_normal().string();
  const TomlDocument scene = [&] {
    try {
      return TomlDocument::from_file(spec.base_scene_file);
    } catch (const InputError& e) {
      if (e.line()) throw;  // a syntax error in the scene: its own file and line
      root.fail("base_scene", "cannot read the base scene " + spec.base_scene_source);
    }
  }();
  spec.base_scene_text = scene.text();
  const toml::table base_table = toml::parse(spec.base_scene_text);
  spec.evaluator = root.string("evaluator");
  spec.evaluator_line = root.line_of("evaluator");

  // [[free]]
  const std::vector<TableReader> frees = root.tables("free");
  const toml::array* raw_frees = raw["free"].as_array();
  for (std::size_t i = 0; i < frees.size(); ++i) {
    TableReader f = frees[i];
    FreeParameter p;
    p.line = f.line();
    p.key = f.string("key");
    ScenePath path;
    try {
      path = parse_scene_path(p.key);
    } catch (const std::invalid_argument& e) {
      f.fail("key", e.what());
    }
    const toml::node* node = find_scene_value(base_table, path);
    if (node && !number_of(node))
      f.fail("key", "the base scene sets '" + p.key + "' to " + describe_toml_value(*node) + "; only numbers are calibrated");
    p.base_value = number_of(node);
    p.mode = f.string("mode", {"absolute", "scale"}) == "scale" ? FreeMode::scale : FreeMode::absolute;
    if (p.mode == FreeMode::scale && (!p.base_value || *p.base_value == 0.0))
      f.fail("mode", "\"scale\" multiplies the base scene's value of '" + p.key + "', which the scene " +
                         (p.base_value ? "sets to 0" : "does not set") + "; use mode = \"absolute\"" +
                         (p.base_value ? "" : " or write the key into the base scene"));
    p.lower = f.number("lower");
    p.upper = f.number("upper", NumberRange::greater_than(p.lower).described_as(
                                    "a number > lower (" + shortest_number_text(p.lower) + ")"));
    p.start = f.number("start", NumberRange::closed(p.lower, p.upper));
    p.entry = f.path();
    p.lower_line = f.line_of("lower");
    p.upper_line = f.line_of("upper");
    p.start_line = f.line_of("start");
    f.allow({"also"});
    if (f.has("also")) {
      const toml::array* also = raw_frees->get(i)->as_table()->get("also")->as_array();
      if (!also || also->empty())
        f.fail("also", "expected a non-empty array of scene keys, e.g. also = [\"contact.wall.rolling_friction\"]");
      if (p.mode != FreeMode::absolute)
        f.fail("also", "only a free value with mode = \"absolute\" can set other keys to the same value");
      for (const toml::node& k : *also) {
        const auto name = k.value<std::string>();
        if (!name) f.fail("also", "expected scene keys as strings, got " + describe_toml_value(k));
        ScenePath also_path;
        try {
          also_path = parse_scene_path(*name);
        } catch (const std::invalid_argument& e) {
          f.fail("also", e.what());
        }
        const toml::node* also_node = find_scene_value(base_table, also_path);
        if (also_node && !number_of(also_node))
          f.fail("also", "the base scene sets '" + *name + "' to " + describe_toml_value(*also_node) + "; only numbers are calibrated");
        if (*name == p.key || std::find(p.also.begin(), p.also.end(), *name) != p.also.end())
          f.fail("also", "'" + *name + "' is named twice in this free value");
        p.also.push_back(*name);
      }
    }
    for (const FreeParameter& q : spec.free)
      for (const std::string& mine : free_keys(p))
        for (const std::string& theirs : free_keys(q))
          if (mine == theirs)
            f.fail(mine == p.key ? "key" : "also",
                   "'" + mine + "' is already free (line " + std::to_string(q.line) + ")");
    f.finish();
    spec.free.push_back(p);
  }

  // [[condition]]
  const std::vector<TableReader> conds = root.optional_tables("condition");
  const toml::array* raw_conds = raw["condition"].as_array();
  for (std::size_t i = 0; i < conds.size(); ++i) {
    TableReader c = conds[i];
    CalibrationCondition cond;
    cond.line = c.line();
    cond.name = c.string("name");
    if (cond.name.empty()) c.fail("name", "expected a name, got an empty string");
    for (const auto& other : spec.conditions)
      if (other.name == cond.name) c.fail("name", "the condition \"" + cond.name + "\" is declared twice");
    c.allow({"set"});
    if (c.has("set")) {
      const auto* set = raw_conds->get(i)->as_table()->get("set")->as_table();
      if (!set) c.fail("set", "expected a table of scene keys and values, e.g. set = { rest_min = [10] }");
      for (const auto& [k, v] : *set) {
        const std::string key(k.str());
        try {
          parse_scene_path(key);
        } catch (const std::invalid_argument& e) {
          c.fail("set", e.what());
        }
        for (const FreeParameter& fp : spec.free)
          for (const std::string& free_key : free_keys(fp))
            if (free_key == key)
              c.fail("set", "'" + key + "' is a free value (line " + std::to_string(fp.line) + "); a condition cannot set it");
        cond.set.push_back({key, clone_toml_node(v)});
      }
    }
    c.finish();
    spec.conditions.push_back(std::move(cond));
  }
  const bool implicit_condition = spec.conditions.empty();
  if (implicit_condition) spec.conditions.push_back({"base", {}, root.line()});

  // [[target]]
  for (TableReader t : root.tables("target")) {
    CalibrationTarget target;
    target.line = t.line();
    if (implicit_condition) {
      target.condition = t.string_or("condition", "base", {"base"});
    } else {
      std::vector<std::string> names;
      for (const auto& c : spec.conditions) names.push_back(c.name);
      target.condition = t.string("condition", names);
    }
    target.observable = t.string("observable");
    target.line = t.line_of("observable");
    target.entry = t.path();
    target.value = t.number("value");
    target.tolerance = t.number("tolerance", NumberRange::positive());
    target.source = t.string("source");
    t.finish();
    spec.targets.push_back(target);
  }

  if (auto r = root.optional_table("repeats")) {
    spec.repeats.line = r->line();
    spec.repeats.count = static_cast<int>(r->integer_or("count", 1, NumberRange::closed(1, 1000)));
    spec.repeats.seed_key = r->string_or("seed_key", "seed");
    try {
      parse_scene_path(spec.repeats.seed_key);
    } catch (const std::invalid_argument& e) {
      r->fail("seed_key", e.what());
    }
    r->finish();
  }
  if (const toml::node* s = find_scene_value(base_table, parse_scene_path(spec.repeats.seed_key)))
    if (const auto* i = s->as_integer()) spec.repeats.first_seed = static_cast<long>(i->get());

  if (auto o = root.optional_table("optimiser")) {
    spec.optimiser.method = o->string_or("method", "bobyqa", {"bobyqa", "neldermead"}) == "neldermead"
                                ? OptimiserMethod::neldermead
                                : OptimiserMethod::bobyqa;
    spec.optimiser.max_evaluations =
        static_cast<int>(o->integer_or("max_evaluations", spec.optimiser.max_evaluations, NumberRange::closed(1, 100000)));
    spec.optimiser.initial_step = o->number_or("initial_step", spec.optimiser.initial_step,
                                               NumberRange{0.0, false, 1.0, true, {}});
    spec.optimiser.xtol_rel = o->number_or("xtol_rel", spec.optimiser.xtol_rel, NumberRange::non_negative());
    spec.optimiser.stop_within_tolerance = o->boolean_or("stop_within_tolerance", spec.optimiser.stop_within_tolerance);
    o->finish();
  }
  root.finish();
  return spec;
}

std::vector<SceneEdit> run_edits(const CalibrationSpec& spec, const std::vector<double>& p,
                                 std::size_t condition, int repeat) {
  std::vector<SceneEdit> edits;
  for (std::size_t i = 0; i < spec.free.size(); ++i)
    for (const std::string& key : free_keys(spec.free[i]))
      edits.push_back(number_edit(key, spec.free[i].scene_value(p.at(i))));
  const auto& c = spec.conditions.at(condition);
  edits.insert(edits.end(), c.set.begin(), c.set.end());
  if (spec.repeats.count > 1)
    edits.push_back({spec.repeats.seed_key,
                     std::make_shared<toml::value<std::int64_t>>(spec.repeats.first_seed + repeat)});
  return edits;
}

}  // namespace thixodem::io
