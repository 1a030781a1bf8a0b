#pragma once
// The calibration file of `thixodem calibrate` (format reference: docs/CALIBRATION.md) and the
// edits of a scene's TEXT that a calibration makes.
//
// A calibration file names a base scene (any scene an evaluator reads: a coupled scene, a
// kinetics scenario) and declares which of its values are free, within which bounds, under
// which conditions the scene is run and which observables must match which targets:
//
//   base_scene = "../paper/series1.toml"   # relative to the calibration file
//   evaluator  = "kinetics"                # driver/evaluation.hpp: which run gives the numbers
//   [[free]]     key = "mortar.kappa", mode = "scale" | "absolute", lower, upper, start,
//                also = ["..."] (absolute only: other keys that take the same value)
//   [[condition]] name = "rest 10 min", set = { "schedule" = [...], "rest_min" = [10] }
//   [[target]]   condition, observable, value, tolerance, source
//   [repeats]    count, seed_key            (the same point with other seeds: noise)
//   [optimiser]  method, max_evaluations, initial_step, xtol_rel, stop_within_tolerance
//
// Every problem is an io::InputError naming the calibration file, the line, the key and what
// was expected. Scene keys are written as dotted paths from the scene's root
// ("contact.particle.k_n_N_per_m", "schedule[2].duration_s", arrays numbered from 1 as in
// every message of the project); the scene is edited as a TOML tree (toml++), serialised and
// re-read by the evaluator's own reader, so a value the reader refuses gets that reader's
// file:line:key error and every key the reader knows is calibratable.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace thixodem::io {

// "contact.particle.k_n_N_per_m", "schedule[2].duration_s": table keys and 1-based array
// indices. Keys are bare TOML keys (letters, digits, '_', '-').
struct ScenePath {
  struct Part {
    std::string key;          // empty for an index
    std::size_t index = 0;    // 0-based array index when key is empty
  };
  std::vector<Part> parts;
  std::string text;
};
// Throws std::invalid_argument with what is wrong.
ScenePath parse_scene_path(const std::string& text);

// One value written into the scene: the path and a TOML value (number, array, table, ...).
struct SceneEdit {
  std::string path;
  std::shared_ptr<const toml::node> value;
};
SceneEdit number_edit(std::string path, double value);
// A copy of any TOML node, as an edit value.
std::shared_ptr<const toml::node> clone_toml_node(const toml::node& node);

// The node at `path` in `root`, or nullptr when absent.
const toml::node* find_scene_value(const toml::table& root, const ScenePath& path);

// Applies `edits` in order to `root` (missing tables on the way are created; a missing array
// element is an error). Throws std::invalid_argument naming the path.
void apply_scene_edits(toml::table& root, const std::vector<SceneEdit>& edits);

// The scene text with `edits` applied: parsed by toml++, edited, re-serialised. Comments and
// the order of keys are not kept (this text is what an evaluation reads; calibrated.toml is
// written with mark_scene_values instead). Throws std::invalid_argument.
std::string edit_scene_text(const std::string& text, const std::vector<SceneEdit>& edits);

// The shortest decimal text that reads back as exactly x ("1200", "0.3", "6.25e-05").
std::string shortest_number_text(double x);

// One changed number of a calibrated scene.
struct MarkedValue {
  std::string path;
  double value;
};

// The ORIGINAL scene text with each value of `values` replaced on its own line and the line
// marked with a comment "# <note>: was <old value>" (the line's own comment kept after it);
// every other line, comment and blank is kept byte for byte. A key the scene does not set is
// added to its table (after the table's header; at the top for root keys; a new table at the
// end when the table does not exist), marked "<note>: not set before". The result is checked:
// parsed, it must equal the original with the values set (std::logic_error otherwise). A path
// whose value is not a number, or a missing key that cannot be added on a line of its own (in
// an inline table, a missing array element), is a std::invalid_argument naming the path.
std::string mark_scene_values(const std::string& original, const std::vector<MarkedValue>& values,
                              const std::string& note);

enum class FreeMode { absolute, scale };

// A free value of the scene. lower/upper/start are in the mode's units: the key's own units for
// "absolute", factors on the base scene's value for "scale".
struct FreeParameter {
  std::string key;
  // Other scene keys set to the same value at every point (one physical value written in two
  // places, e.g. the rolling resistance of the particles and of the walls). Absolute mode only.
  std::vector<std::string> also;
  FreeMode mode = FreeMode::absolute;
  double lower = 0.0, upper = 0.0, start = 0.0;
  std::optional<double> base_value;  // the base scene's value of the key (absent: not set there)
  long line = 0;                     // of the [[free]] entry in the calibration file
  std::string entry;                 // "free[2]": how messages name the entry
  long lower_line = 0, upper_line = 0, start_line = 0;
  // The scene value for an optimiser coordinate p (mode units).
  double scene_value(double p) const { return mode == FreeMode::scale ? p * *base_value : p; }
};

// The scene keys a free value sets: its key, then `also` in the file's order.
std::vector<std::string> free_keys(const FreeParameter& p);

struct CalibrationCondition {
  std::string name;
  std::vector<SceneEdit> set;  // the scene values this condition's runs override
  long line = 0;
};

struct CalibrationTarget {
  std::string condition;     // a condition's name
  std::string observable;    // an evaluator's observable name
  double value = 0.0;        // measured
  double tolerance = 0.0;    // > 0: the residual is (simulated - value) / tolerance
  std::string source;        // where the value comes from ("Table 1")
  long line = 0;             // of its observable key
  std::string entry;         // "target[1]"
};

struct RepeatSettings {
  int count = 1;                  // runs per condition and point, with seeds seed, seed+1, ...
  std::string seed_key = "seed";  // the scene key that holds the seed (only set when count > 1)
  long first_seed = 1;            // the base scene's seed (1 when it sets none)
  long line = 0;                  // of [repeats] (0: absent)
};

enum class OptimiserMethod { bobyqa, neldermead };
const char* to_string(OptimiserMethod m);

struct OptimiserSettings {
  OptimiserMethod method = OptimiserMethod::bobyqa;
  int max_evaluations = 30;          // points (each point: conditions x repeats runs)
  double initial_step = 0.25;        // first step, as a fraction of each [lower, upper]
  double xtol_rel = 1e-3;            // stop when a step moves every coordinate less than this (of its range)
  bool stop_within_tolerance = true; // stop at the first point whose residuals are all within [-1, 1]
};

struct CalibrationSpec {
  std::string source_name;            // the calibration file as named
  std::string text;                   // its full text
  std::filesystem::path base_scene_file;
  std::string base_scene_source;      // as messages name it
  std::string base_scene_text;
  std::string evaluator;
  long evaluator_line = 0;
  std::vector<FreeParameter> free;
  std::vector<CalibrationCondition> conditions;  // at least one ("base" when none is declared)
  std::vector<CalibrationTarget> targets;
  RepeatSettings repeats;
  OptimiserSettings optimiser;
};

// Reads and checks a calibration file and its base scene (read as TOML here; the evaluator's
// reader checks it before the first run). Throws io::InputError.
CalibrationSpec read_calibration(const std::filesystem::path& file);
// The same from text; `base_dir` resolves a relative base_scene.
CalibrationSpec parse_calibration(std::string text, std::string source_name,
                                  const std::filesystem::path& base_dir);

// The scene edits of one run: the free values at point `p` (mode units, one per free
// parameter), then the condition's values, then the seed of repeat `repeat` (when count > 1).
std::vector<SceneEdit> run_edits(const CalibrationSpec& spec, const std::vector<double>& p,
                                 std::size_t condition, int repeat);

}  // namespace thixodem::io
