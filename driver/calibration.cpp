#include "driver/calibration.hpp"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "io/input_error.hpp"
#include "thixodem_version.hpp"

namespace thixodem::driver {
namespace {

std::string num(double x) { return io::shortest_number_text(x); }

// A CSV header field: quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string short_num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

std::string duration_text(double s) {
  char b[32];
  if (s < 60) std::snprintf(b, sizeof b, "%.1f s", s);
  else if (s < 3600) std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else std::snprintf(b, sizeof b, "%.2f h", s / 3600);
  return b;
}

std::vector<double> to_point(const io::CalibrationSpec& spec, const double* u) {
  std::vector<double> p;
  for (std::size_t i = 0; i < spec.free.size(); ++i) {
    const auto& f = spec.free[i];
    p.push_back(f.lower + std::clamp(u[i], 0.0, 1.0) * (f.upper - f.lower));
  }
  return p;
}

std::string run_source(const io::CalibrationSpec& spec, std::size_t condition) {
  return spec.base_scene_source + " (as edited for the calibration, condition \"" + spec.conditions[condition].name + "\")";
}

// The loop's state, passed through NLopt's C callback.
struct Loop {
  const io::CalibrationSpec& spec;
  EnsemblePool& pool;
  const CalibrationOptions& options;
  CalibrationResult result;
  std::exception_ptr failure;
  bool stopped_within_tolerance = false;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  double executing_wall_s = 0.0;  // wall time of the points that ran something
  int executing_points = 0;
};

void print(const Loop& loop, const std::string& line) {
  if (loop.options.print) loop.options.print(line);
}

CalibrationPoint evaluate_point(Loop& loop, const std::vector<double>& p) {
  const auto& spec = loop.spec;
  CalibrationPoint pt;
  pt.index = static_cast<int>(loop.result.points.size()) + 1;
  pt.p = p;
  for (std::size_t i = 0; i < spec.free.size(); ++i) pt.values.push_back(spec.free[i].scene_value(p[i]));
  const auto t0 = std::chrono::steady_clock::now();
  const EvaluationBatch batch = run_evaluations(loop.pool, calibration_jobs(spec, p, loop.options.threads), loop.options.cache_dir);
  pt.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  pt.executed = batch.executed;
  pt.from_cache = batch.from_cache;
  for (const auto& r : batch.records) {
    pt.runs.push_back(r.observables);
    pt.ranks.push_back(r.rank);
    pt.run_wall_s.push_back(r.wall_s);
    pt.run_cached.push_back(r.from_cache);
  }
  const std::size_t repeats = static_cast<std::size_t>(spec.repeats.count);
  for (const auto& t : spec.targets) {
    std::size_t c = 0;
    while (spec.conditions[c].name != t.condition) ++c;
    double sum = 0.0;
    for (std::size_t r = 0; r < repeats; ++r) {
      const Observables& o = batch.records[c * repeats + r].observables;
      const auto it = o.find(t.observable);
      if (it == o.end() || !std::isfinite(it->second))
        throw std::runtime_error("evaluation " + std::to_string(pt.index) + ": the run of condition \"" + t.condition +
                                 "\" gave no finite " + t.observable);
      sum += it->second;
    }
    const double sim = sum / static_cast<double>(repeats);
    pt.simulated.push_back(sim);
    pt.residuals.push_back((sim - t.value) / t.tolerance);
    pt.objective += pt.residuals.back() * pt.residuals.back();
  }
  return pt;
}

void print_point(Loop& loop, const CalibrationPoint& pt) {
  const auto& spec = loop.spec;
  std::string s = "eval " + std::to_string(pt.index) + "/" + std::to_string(spec.optimiser.max_evaluations) + ":";
  for (std::size_t i = 0; i < spec.free.size(); ++i) s += " " + spec.free[i].key + " = " + short_num(pt.values[i]);
  s += " |";
  for (std::size_t t = 0; t < spec.targets.size(); ++t)
    s += " " + spec.targets[t].condition + ": " + spec.targets[t].observable + " = " + short_num(pt.simulated[t]) +
         " (target " + short_num(spec.targets[t].value) + ", r " + (pt.residuals[t] >= 0 ? "+" : "") +
         short_num(pt.residuals[t]) + ")";
  s += " | objective " + short_num(pt.objective);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop.start).count();
  s += " | " + std::to_string(pt.executed) + " run" + (pt.executed == 1 ? "" : "s") + ", " +
       std::to_string(pt.from_cache) + " cached, " + duration_text(pt.wall_s) + "; elapsed " + duration_text(elapsed);
  const int left = spec.optimiser.max_evaluations - pt.index;
  if (loop.executing_points > 0 && left > 0)
    s += ", ETA <= " + duration_text(left * loop.executing_wall_s / loop.executing_points);
  print(loop, s);
}

double objective(unsigned n, const double* u, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free algorithms only
  auto& loop = *static_cast<Loop*>(data);
  try {
    CalibrationPoint pt = evaluate_point(loop, to_point(loop.spec, u));
    if (pt.executed > 0) {
      loop.executing_wall_s += pt.wall_s;
      ++loop.executing_points;
    }
    loop.result.executed += pt.executed;
    loop.result.from_cache += pt.from_cache;
    const double f = pt.objective;
    const bool within = pt.within_tolerance();
    loop.result.points.push_back(std::move(pt));
    print_point(loop, loop.result.points.back());
    if (within && loop.spec.optimiser.stop_within_tolerance) loop.stopped_within_tolerance = true;
    return f;
  } catch (...) {
    loop.failure = std::current_exception();
    return HUGE_VAL;
  }
}

}  // namespace

bool CalibrationPoint::within_tolerance() const {
  for (double r : residuals)
    if (!(std::abs(r) <= 1.0)) return false;
  return true;
}

std::vector<EvaluationJob> calibration_jobs(const io::CalibrationSpec& spec, const std::vector<double>& p, int threads) {
  std::vector<EvaluationJob> jobs;
  for (std::size_t c = 0; c < spec.conditions.size(); ++c)
    for (int r = 0; r < spec.repeats.count; ++r) {
      EvaluationJob j;
      j.evaluator = spec.evaluator;
      j.input.scene_text = io::edit_scene_text(spec.base_scene_text, io::run_edits(spec, p, c, r));
      j.input.source_name = run_source(spec, c);
      j.input.threads = threads;
      jobs.push_back(std::move(j));
    }
  return jobs;
}

void check_calibration(const io::CalibrationSpec& spec, int threads) {
  const Evaluator* e = evaluator_registry().find(spec.evaluator);
  if (!e) {
    std::string known;
    for (const auto& n : evaluator_registry().names()) known += (known.empty() ? "\"" : ", \"") + n + "\"";
    throw io::InputError(spec.source_name, spec.evaluator_line, "evaluator", "expected one of " + known + ", got \"" + spec.evaluator + "\"");
  }
  for (const auto& t : spec.targets) {
    if (std::find(e->observables.begin(), e->observables.end(), t.observable) != e->observables.end()) continue;
    std::string known;
    for (const auto& n : e->observables) known += (known.empty() ? "\"" : ", \"") + n + "\"";
    throw io::InputError(spec.source_name, t.line, t.entry + ".observable",
                         "the evaluator \"" + spec.evaluator + "\" gives " + known + ", not \"" + t.observable + "\"");
  }
  // the base scene as it is: its own file, line and key
  e->check({spec.base_scene_text, spec.base_scene_source, threads});
  std::vector<double> start;
  for (const auto& f : spec.free) start.push_back(f.start);
  if (spec.repeats.count > 1) {  // the seed of the last repeat, at the start point
    try {
      e->check({io::edit_scene_text(spec.base_scene_text, io::run_edits(spec, start, 0, spec.repeats.count - 1)),
                run_source(spec, 0), threads});
    } catch (const std::exception& ex) {
      throw io::InputError(spec.source_name, spec.repeats.line, "repeats.seed_key",
                           "with " + spec.repeats.seed_key + " = " + std::to_string(spec.repeats.first_seed + spec.repeats.count - 1) +
                               " the scene is refused: " + ex.what());
    }
  }
  for (std::size_t i = 0; i < spec.free.size(); ++i) {
    for (const char* which : {"start", "lower", "upper"}) {
      std::vector<double> p = start;
      const auto& f = spec.free[i];
      p[i] = std::string(which) == "lower" ? f.lower : std::string(which) == "upper" ? f.upper : f.start;
      for (std::size_t c = 0; c < spec.conditions.size(); ++c) {
        try {
          e->check({io::edit_scene_text(spec.base_scene_text, io::run_edits(spec, p, c, 0)), run_source(spec, c), threads});
        } catch (const std::exception& ex) {
          const std::string w(which);
          throw io::InputError(spec.source_name, w == "lower" ? f.lower_line : w == "upper" ? f.upper_line : f.start_line,
                               f.entry + "." + w,
                               "with " + f.key + " = " + num(f.scene_value(p[i])) + (spec.conditions.size() > 1 ? " under condition \"" + spec.conditions[c].name + "\"" : "") +
                                   " the scene is refused: " + ex.what());
        }
      }
    }
  }
}

CalibrationResult run_calibration(const io::CalibrationSpec& spec, EnsemblePool& pool, const CalibrationOptions& options) {
  check_calibration(spec, options.threads);
  Loop loop{spec, pool, options, {}, nullptr};
  loop.result.pool = pool.describe();
  loop.result.ranks = pool.size();
  const unsigned n = static_cast<unsigned>(spec.free.size());
  nlopt_opt opt = nlopt_create(spec.optimiser.method == io::OptimiserMethod::bobyqa ? NLOPT_LN_BOBYQA : NLOPT_LN_NELDERMEAD, n);
  if (!opt) throw std::runtime_error("NLopt: cannot create the optimiser");
  struct Guard {
    nlopt_opt o;
    ~Guard() { nlopt_destroy(o); }
  } guard{opt};
  nlopt_set_lower_bounds1(opt, 0.0);
  nlopt_set_upper_bounds1(opt, 1.0);
  nlopt_set_maxeval(opt, spec.optimiser.max_evaluations);
  if (spec.optimiser.xtol_rel > 0) nlopt_set_xtol_abs1(opt, spec.optimiser.xtol_rel);
  nlopt_set_initial_step1(opt, spec.optimiser.initial_step);
  struct Context {
    Loop* loop;
    nlopt_opt opt;
  } ctx{&loop, opt};
  nlopt_set_min_objective(
      opt,
      [](unsigned nn, const double* u, double* g, void* d) {
        auto* c = static_cast<Context*>(d);
        const double f = objective(nn, u, g, c->loop);
        if (c->loop->failure || c->loop->stopped_within_tolerance) nlopt_force_stop(c->opt);
        return f;
      },
      &ctx);
  std::vector<double> u;
  for (const auto& f : spec.free) u.push_back((f.start - f.lower) / (f.upper - f.lower));
  print(loop, "calibrate: " + spec.source_name + " | base scene " + spec.base_scene_source + " | evaluator " + spec.evaluator +
                  " | " + std::to_string(spec.free.size()) + " free, " + std::to_string(spec.targets.size()) + " targets, " +
                  std::to_string(spec.conditions.size() * static_cast<std::size_t>(spec.repeats.count)) +
                  " runs per point | " + io::to_string(spec.optimiser.method) + ", at most " +
                  std::to_string(spec.optimiser.max_evaluations) + " points | " + pool.describe());
  double fmin = 0.0;
  const nlopt_result rc = nlopt_optimize(opt, u.data(), &fmin);
  if (loop.failure) std::rethrow_exception(loop.failure);
  CalibrationResult& res = loop.result;
  if (res.points.empty()) throw std::runtime_error(std::string("NLopt stopped before the first evaluation: ") + nlopt_result_to_string(rc));
  for (std::size_t i = 1; i < res.points.size(); ++i)
    if (res.points[i].objective < res.points[res.best].objective) res.best = i;
  if (loop.stopped_within_tolerance) res.stop_reason = "every target within its tolerance";
  else if (rc == NLOPT_MAXEVAL_REACHED) res.stop_reason = "evaluation budget spent (" + std::to_string(spec.optimiser.max_evaluations) + " points)";
  else if (rc == NLOPT_XTOL_REACHED) res.stop_reason = "steps below xtol_rel";
  else if (rc == NLOPT_FTOL_REACHED) res.stop_reason = "objective change below tolerance";
  else res.stop_reason = std::string("NLopt: ") + nlopt_result_to_string(rc);
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop.start).count();
  return res;
}

std::string calibrated_scene_text(const io::CalibrationSpec& spec, const CalibrationResult& result, const std::string& note) {
  const CalibrationPoint& best = result.points.at(result.best);
  std::vector<io::MarkedValue> values;
  for (std::size_t i = 0; i < spec.free.size(); ++i)
    for (const std::string& key : io::free_keys(spec.free[i])) values.push_back({key, best.values[i]});
  std::string header = "# Calibrated scene: " + spec.base_scene_source + " with the values of evaluation " +
                       std::to_string(best.index) + " of " + spec.source_name + " (" + result.stop_reason +
                       "; objective " + short_num(best.objective) + "). Changed lines are marked \"# " + note + "\".\n";
  return header + io::mark_scene_values(spec.base_scene_text, values, note);
}

std::string evaluations_csv(const io::CalibrationSpec& spec, const CalibrationResult& result) {
  std::string s = "evaluation";
  for (const auto& f : spec.free) s += "," + csv_field(f.key);
  for (const auto& t : spec.targets)
    s += "," + csv_field(t.condition + ":" + t.observable) + "," + csv_field(t.condition + ":" + t.observable + ":residual");
  s += ",objective\n";
  for (const auto& p : result.points) {
    s += std::to_string(p.index);
    for (double v : p.values) s += "," + num(v);
    for (std::size_t t = 0; t < spec.targets.size(); ++t) s += "," + num(p.simulated[t]) + "," + num(p.residuals[t]);
    s += "," + num(p.objective) + "\n";
  }
  return s;
}

std::string calibration_json(const io::CalibrationSpec& spec, const CalibrationResult& result) {
  using nlohmann::json;
  json j;
  j["thixodem"] = std::string(version) + " (git " + git_hash + ")";
  j["calibration"] = spec.source_name;
  j["base_scene"] = spec.base_scene_source;
  j["evaluator"] = spec.evaluator;
  j["optimiser"] = {{"method", io::to_string(spec.optimiser.method)},
                    {"max_evaluations", spec.optimiser.max_evaluations},
                    {"initial_step", spec.optimiser.initial_step},
                    {"xtol_rel", spec.optimiser.xtol_rel}};
  j["pool"] = result.pool;
  j["ranks"] = result.ranks;
  json free = json::array();
  for (const auto& f : spec.free)
    free.push_back({{"key", f.key}, {"also", f.also}, {"mode", f.mode == io::FreeMode::scale ? "scale" : "absolute"}, {"lower", f.lower},
                    {"upper", f.upper}, {"start", f.start}, {"base_value", f.base_value ? json(*f.base_value) : json()}});
  j["free"] = free;
  json targets = json::array();
  for (const auto& t : spec.targets)
    targets.push_back({{"condition", t.condition}, {"observable", t.observable}, {"value", t.value}, {"tolerance", t.tolerance}, {"source", t.source}});
  j["targets"] = targets;
  const CalibrationPoint& best = result.points.at(result.best);
  j["best"] = {{"evaluation", best.index}, {"values", best.values}, {"simulated", best.simulated},
               {"residuals", best.residuals}, {"objective", best.objective}, {"within_tolerance", best.within_tolerance()}};
  j["stop_reason"] = result.stop_reason;
  j["runs_executed"] = result.executed;
  j["runs_from_cache"] = result.from_cache;
  j["wall_s"] = result.wall_s;
  json evals = json::array();
  for (const auto& p : result.points) {
    json runs = json::array();
    for (std::size_t r = 0; r < p.runs.size(); ++r) {
      const std::size_t c = r / static_cast<std::size_t>(spec.repeats.count);
      json obs = json::object();
      for (const auto& [k, v] : p.runs[r]) obs[k] = std::isfinite(v) ? json(v) : json();
      runs.push_back({{"condition", spec.conditions[c].name},
                      {"repeat", r % static_cast<std::size_t>(spec.repeats.count)},
                      {"rank", p.ranks[r]},
                      {"cached", static_cast<bool>(p.run_cached[r])},
                      {"wall_s", p.run_wall_s[r]},
                      {"observables", obs}});
    }
    evals.push_back({{"evaluation", p.index}, {"values", p.values}, {"simulated", p.simulated}, {"residuals", p.residuals},
                     {"objective", p.objective}, {"runs_executed", p.executed}, {"runs_from_cache", p.from_cache},
                     {"wall_s", p.wall_s}, {"runs", runs}});
  }
  j["evaluations"] = evals;
  return j.dump(1) + "\n";
}

}  // namespace thixodem::driver
