#include "driver/flowtable_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "driver/dem_run_session.hpp"
#include "driver/flowtable_sample.hpp"
#include "driver/coupled_section.hpp"
#include "driver/settle_cache.hpp"
#include "io/atomic_file.hpp"
#include "io/bonds_clumps_h5.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/dem_output.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"

namespace thixodem::driver {
namespace fs = std::filesystem;
namespace {

using clock = std::chrono::steady_clock;
constexpr const char* section_name = "flowtable";
constexpr double inf = std::numeric_limits<double>::infinity();

double seconds_since(clock::time_point t0) { return std::chrono::duration<double>(clock::now() - t0).count(); }

std::string g(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}

// The spread and the kinetic energy of the deposit's particles (translation + rotation): a
// stray rolling on the flat, frictional table (spheres without rolling resistance roll on) does
// not keep the deposit from being at rest.
SpreadMeasurement measure(const dem::World& w, const io::CoupledScene& s, double& deposit_kinetic_J) {
  const auto& p = w.particles();
  const double mean_diameter = s.sample.r_min_m + s.sample.r_max_m;  // 2 × the mean radius
  std::vector<std::uint8_t> in;
  const SpreadMeasurement m = measure_spread(p.x, p.radius, s.spread.stray_gap_factor * mean_diameter, &in);
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (in[i]) e += 0.5 * p.mass[i] * (p.v[i].squaredNorm() + 0.4 * p.radius[i] * p.radius[i] * p.omega[i].squaredNorm());
  deposit_kinetic_J = e;
  return m;
}

// The height of the sample's highest particle top, m.
double sample_top_m(const dem::World& w) {
  const auto& p = w.particles();
  double top = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.x[i].z() + p.radius[i]);
  return top;
}

}  // namespace

const char* to_string(FlowPhase p) {
  switch (p) {
    case FlowPhase::rest: return "rest";
    case FlowPhase::lift: return "lift";
    case FlowPhase::drops: return "drops";
    case FlowPhase::spread: return "spread";
    case FlowPhase::done: return "done";
  }
  return "?";
}

std::vector<std::string> flowtable_row_columns() {
  return {"phase", "test", "rest_min", "t_s", "t_dem_s", "t_since_lift_s", "dem_window_s",
          "physical_s", "spread_diameter_mm", "diameter_x_mm", "diameter_y_mm", "centre_x_mm", "centre_y_mm", "deposit_particles",
          "strays", "deposit_height_mm", "kinetic_energy_J", "at_rest_threshold_J", "cone_lift_mm",
          "table_z_mm", "shear_rate_dem_per_s", "shear_rate_p90_per_s", "shear_rate_kinetics_per_s",
          "x_h", "x_d", "x_f", "kinetics_negative_clamps", "target_clumped", "target_flocculated",
          "target_dispersed", "clumped", "flocculated", "dispersed", "unmet_flocculated", "bonds",
          "clumps", "bonds_made", "bonds_deleted", "bonds_broken_by_stress", "clump_merges",
          "k_nt_N_per_m", "k_st_N_per_m", "dt_s"};
}

std::vector<double> flowtable_row_values(const FlowTableRow& r) {
  const MacroRecord& m = r.macro;
  auto d = [](auto x) { return static_cast<double>(x); };
  return {d(static_cast<int>(r.phase)), d(r.test), r.rest_min, m.t_s, m.t_dem_s, r.t_since_lift_s,
          m.dem_window_s, m.physical_s, r.spread.diameter_m * 1e3, r.spread.diameters_m[0] * 1e3,
          r.spread.diameters_m[1] * 1e3, r.spread.centre_m[0] * 1e3, r.spread.centre_m[1] * 1e3,
          d(r.spread.deposit_particles), d(r.spread.strays),
          r.spread.height_m * 1e3, r.kinetic_energy_J, r.at_rest_threshold_J, r.cone_lift_m * 1e3,
          r.table_z_m * 1e3, m.shear_rate_dem_per_s, m.shear_rate_p90_per_s,
          m.shear_rate_kinetics_per_s, m.x_h, m.x_d, m.x_f, d(m.kinetics_negative_clamps),
          d(m.target_clumped), d(m.target_flocculated), d(m.target_dispersed), d(m.clumped),
          d(m.flocculated), d(m.dispersed), d(m.unmet_flocculated), d(m.bonds), d(m.clumps),
          d(m.bonds_made), d(m.bonds_deleted), d(m.bonds_broken_by_stress), d(m.clump_merges),
          m.k_nt_N_per_m, m.k_st_N_per_m, m.dt_s};
}

nlohmann::json to_json(const FlowTableOutcome& o) {
  return {{"rest_min", o.rest_min},
          {"spread_diameter_mm", o.spread_diameter_mm},
          {"diameters_mm", {o.diameters_mm[0], o.diameters_mm[1]}},
          {"centre_mm", {o.centre_mm[0], o.centre_mm[1]}},
          {"deposit_particles", o.deposit_particles},
          {"strays", o.strays},
          {"deposit_height_mm", o.deposit_height_mm},
          {"wall_s", o.wall_s},
          {"came_to_rest", o.came_to_rest},
          {"rest_criterion", o.rest_criterion},
          {"dem_steps", o.dem_steps},
          {"dem_time_s", o.dem_time_s},
          {"kinetic_energy_J", o.kinetic_energy_J},
          {"at_rest_threshold_J", o.at_rest_threshold_J},
          {"lift_height_mm", o.lift_height_mm},
          {"drops", o.drops},
          {"at_lift",
           {{"x_h", o.x_h}, {"x_d", o.x_d}, {"x_f", o.x_f}, {"clumped", o.clumped},
            {"flocculated", o.flocculated}, {"dispersed", o.dispersed}, {"bonds", o.bonds},
            {"clumps", o.clumps}, {"k_nt_N_per_m", o.k_nt_N_per_m}, {"k_st_N_per_m", o.k_st_N_per_m}}}};
}

FlowTableOutcome outcome_from_json(const nlohmann::json& j) {
  FlowTableOutcome o;
  o.rest_min = j.at("rest_min");
  o.spread_diameter_mm = j.at("spread_diameter_mm");
  o.diameters_mm = {j.at("diameters_mm").at(0).get<double>(), j.at("diameters_mm").at(1).get<double>()};
  o.centre_mm = {j.at("centre_mm").at(0).get<double>(), j.at("centre_mm").at(1).get<double>()};
  o.deposit_particles = j.at("deposit_particles");
  o.strays = j.at("strays");
  o.deposit_height_mm = j.at("deposit_height_mm");
  o.wall_s = j.at("wall_s");
  o.came_to_rest = j.at("came_to_rest");
  o.rest_criterion = j.value("rest_criterion", std::string());
  o.dem_steps = j.at("dem_steps");
  o.dem_time_s = j.at("dem_time_s");
  o.kinetic_energy_J = j.at("kinetic_energy_J");
  o.at_rest_threshold_J = j.at("at_rest_threshold_J");
  o.lift_height_mm = j.at("lift_height_mm");
  o.drops = j.at("drops");
  const nlohmann::json& a = j.at("at_lift");
  o.x_h = a.at("x_h");
  o.x_d = a.at("x_d");
  o.x_f = a.at("x_f");
  o.clumped = a.at("clumped");
  o.flocculated = a.at("flocculated");
  o.dispersed = a.at("dispersed");
  o.bonds = a.at("bonds");
  o.clumps = a.at("clumps");
  o.k_nt_N_per_m = a.at("k_nt_N_per_m");
  o.k_st_N_per_m = a.at("k_st_N_per_m");
  return o;
}

// ---- one test --------------------------------------------------------------------------------

FlowTableTest::FlowTableTest(const io::CoupledScene& scene, CoupledSample& sample, const FlowTableWalls& walls,
                             int test_index, double rest_min)
    : scene_(scene), sample_(sample), walls_(walls), test_(test_index),
      rest_min_(rest_min) {
  // a drop: the table rises by height over the period less the fall, then falls back in the
  // time a free fall from that height takes (the particles leave the table and land on it as
  // it stops: the standard's cam-lifted, freely falling table)
  const double g_eff = sample_.world().config().gravity.norm();
  if (scene_.drops.count > 0) {
    fall_s_ = std::sqrt(2.0 * scene_.drops.height_m / g_eff);
    if (fall_s_ >= scene_.drops.period_s)  // the scene reader asks for twice the fall
      throw std::invalid_argument("FlowTableTest: a drop period shorter than its fall");
    rise_s_ = scene_.drops.period_s - fall_s_;
  }
  p_.start_step = sample_.world().step_count();
  p_.at_lift.rest_min = rest_min_;
}

double FlowTableTest::lift_duration_s() const { return p_.lift_height_m / scene_.cone.lift_speed_m_per_s; }
double FlowTableTest::drops_end_s() const {
  return lift_duration_s() + static_cast<double>(scene_.drops.count) * scene_.drops.period_s;
}

double FlowTableTest::cone_lift_at(double t) const {
  return std::clamp(t * scene_.cone.lift_speed_m_per_s, 0.0, p_.lift_height_m);
}

double FlowTableTest::table_z_at(double t) const {
  const double t0 = lift_duration_s();
  if (scene_.drops.count == 0 || t <= t0 || t >= drops_end_s()) return 0.0;
  const double tau = std::fmod(t - t0, scene_.drops.period_s);
  const double h = scene_.drops.height_m;
  return tau <= rise_s_ ? h * tau / rise_s_ : h * std::max(0.0, 1.0 - (tau - rise_s_) / fall_s_);
}

double FlowTableTest::next_breakpoint(double t) const {
  const double eps = 1e-12;
  const double lift_end = lift_duration_s();
  if (t < lift_end - eps) return lift_end;
  for (int j = 0; j < scene_.drops.count; ++j) {
    const double a = lift_end + j * scene_.drops.period_s;
    if (t < a + rise_s_ - eps) return a + rise_s_;
    if (t < a + scene_.drops.period_s - eps) return a + scene_.drops.period_s;
  }
  return inf;
}

std::uint64_t FlowTableTest::macro_steps_now() const {
  return std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(scene_.coupling.macro_step_s / sample_.world().dt_s())));
}

FlowTableRow FlowTableTest::next() {
  if (finished()) throw std::logic_error("FlowTableTest::next: the test is finished");
  const auto t0 = clock::now();
  FlowTableRow row = p_.phase == FlowPhase::rest ? rest_unit() : macro_unit();
  p_.wall_s += seconds_since(t0);
  p_.last = row;
  return row;
}

FlowTableRow FlowTableTest::rest_unit() {
  dem::World& w = sample_.world();
  FlowTableRow row;
  row.phase = FlowPhase::rest;
  row.test = test_;
  row.rest_min = rest_min_;
  const double rest_s = 60.0 * rest_min_ - sample_.population().t_s;
  if (rest_s < -1e-9) throw std::logic_error("FlowTableTest: the sample is past its test time");
  row.macro = rest_s > 0.0 ? sample_.rest(rest_s) : sample_.reclassify_now();
  // at most until the rim clears the settled column (its highest particle top plus a particle
  // diameter); macro_unit ends it earlier once the rim clears the sample as it stands then
  p_.lift_height_m = scene_.cone.lift_height_m > 0.0 ? scene_.cone.lift_height_m
                                                      : sample_top_m(w) + 2.0 * scene_.sample.r_max_m;
  p_.lift_start_dem_s = w.time_s();
  FlowTableOutcome& a = p_.at_lift;
  a.x_h = row.macro.x_h;
  a.x_d = row.macro.x_d;
  a.x_f = row.macro.x_f;
  a.clumped = row.macro.clumped;
  a.flocculated = row.macro.flocculated;
  a.dispersed = row.macro.dispersed;
  a.bonds = row.macro.bonds;
  a.clumps = row.macro.clumps;
  a.k_nt_N_per_m = row.macro.k_nt_N_per_m;
  a.k_st_N_per_m = row.macro.k_st_N_per_m;
  row.spread = measure(w, scene_, row.kinetic_energy_J);
  row.at_rest_threshold_J = scene_.spread.kinetic_energy_ratio * settle_energy_scale(w);
  p_.phase = FlowPhase::lift;
  return row;
}

FlowTableRow FlowTableTest::macro_unit() {
  dem::World& w = sample_.world();
  FlowTableRow row;
  row.phase = p_.phase;
  row.test = test_;
  row.rest_min = rest_min_;
  const std::uint64_t n = macro_steps_now();
  const double dt = w.dt_s();
  sample_.begin_macro_step();
  for (std::uint64_t done = 0; done < n;) {
    // chunks end at the motions' breakpoints (the end of the lift, a drop's top and bottom), and
    // each wall moves at the speed that lands it on its prescribed height at the chunk's end
    const double t = w.time_s() - p_.lift_start_dem_s;
    std::uint64_t chunk = n - done;
    const double tb = next_breakpoint(t);
    if (std::isfinite(tb))
      chunk = std::min<std::uint64_t>(
          chunk, std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil((tb - t) / dt - 1e-6))));
    const double span = static_cast<double>(chunk) * dt;
    const double vc = (cone_lift_at(t + span) - w.wall_state(walls_.cone).offset.z()) / span;
    const double vt = (table_z_at(t + span) - w.wall_state(walls_.table).offset.z()) / span;
    w.set_wall_velocity(walls_.cone, dem::Vec3(0.0, 0.0, vc));
    w.set_wall_velocity(walls_.table, dem::Vec3(0.0, 0.0, vt));
    w.set_wall_velocity(walls_.rim, dem::Vec3(0.0, 0.0, vt));
    sample_.step_dem(chunk);
    done += chunk;
  }
  // the kinetics advance by the DEM time (physical time = DEM time, as in the viscometer's window)
  row.macro = sample_.end_macro_step(static_cast<double>(n) * dt);
  const double t = w.time_s() - p_.lift_start_dem_s;
  row.t_since_lift_s = t;
  row.spread = measure(w, scene_, row.kinetic_energy_J);
  row.at_rest_threshold_J = scene_.spread.kinetic_energy_ratio * settle_energy_scale(w);
  row.cone_lift_m = w.wall_state(walls_.cone).offset.z();
  row.table_z_m = w.wall_state(walls_.table).offset.z();

  if (p_.phase == FlowPhase::lift && !(scene_.cone.lift_height_m > 0.0)) {
    // The lift ends once the rim clears the sample as it stands now (its highest particle top
    // plus a particle diameter): the settled column falls out of the cone as it rises, and
    // lifting an empty cone on to the settled column's height changes nothing but the cost.
    if (row.cone_lift_m > sample_top_m(w) + 2.0 * scene_.sample.r_max_m && row.cone_lift_m < p_.lift_height_m)
      p_.lift_height_m = row.cone_lift_m;
  }
  const double end_of_motion = drops_end_s();
  p_.phase = t < lift_duration_s() - 1e-12 ? FlowPhase::lift
             : t < end_of_motion - 1e-12   ? FlowPhase::drops
                                           : FlowPhase::spread;
  if (p_.phase == FlowPhase::spread) {
    const double since = t - end_of_motion;
    const double still_s = p_.stillness.update(
        since, {row.spread.diameters_m[0] * 1e3, row.spread.diameters_m[1] * 1e3}, scene_.spread.steady_mm);
    const bool may_end = since >= scene_.spread.min_s - 1e-12;
    const bool energy_rest = may_end && row.kinetic_energy_J < row.at_rest_threshold_J;
    const bool steady = may_end && scene_.spread.steady_s > 0.0 && still_s >= scene_.spread.steady_s - 1e-12;
    if (energy_rest || steady || since >= scene_.spread.max_s - 1e-12) {
      for (std::size_t set : {walls_.cone, walls_.table, walls_.rim}) w.set_wall_velocity(set, dem::Vec3::Zero());
      FlowTableOutcome& o = p_.at_lift;  // the outcome grows from the state at the lift
      o.came_to_rest = energy_rest || steady;
      o.rest_criterion = energy_rest ? "kinetic_energy" : steady ? "spread_steady" : "";
      p_.phase = FlowPhase::done;
    }
  }
  return row;
}

FlowTableOutcome FlowTableTest::outcome() const {
  if (!finished()) throw std::logic_error("FlowTableTest::outcome: the test is not finished");
  FlowTableOutcome o = p_.at_lift;
  const FlowTableRow& r = p_.last;
  o.rest_min = rest_min_;
  o.spread_diameter_mm = r.spread.diameter_m * 1e3;
  o.diameters_mm = {r.spread.diameters_m[0] * 1e3, r.spread.diameters_m[1] * 1e3};
  o.centre_mm = {r.spread.centre_m[0] * 1e3, r.spread.centre_m[1] * 1e3};
  o.deposit_particles = r.spread.deposit_particles;
  o.strays = r.spread.strays;
  o.deposit_height_mm = r.spread.height_m * 1e3;
  o.wall_s = p_.wall_s;
  o.dem_steps = sample_.world().step_count() - p_.start_step;
  o.dem_time_s = r.t_since_lift_s;
  o.kinetic_energy_J = r.kinetic_energy_J;
  o.at_rest_threshold_J = r.at_rest_threshold_J;
  o.lift_height_mm = p_.lift_height_m * 1e3;
  o.drops = scene_.drops.count;
  return o;
}

// ---- the run ---------------------------------------------------------------------------------

std::string flowtable_test_dir_name(double rest_min) {
  char b[48];
  std::snprintf(b, sizeof b, "rest-%gmin", rest_min);
  return b;
}

std::optional<double> table1_diameter_mm(std::optional<int> series, double rest_min) {
  if (!series || *series < 1 || *series > 3) return std::nullopt;
  static constexpr double fresh[3] = {210.0, 253.0, 265.0}, rested[3] = {135.0, 182.0, 205.0};
  if (std::abs(rest_min) < 1e-9) return fresh[*series - 1];
  if (std::abs(rest_min - 10.0) < 1e-9) return rested[*series - 1];
  return std::nullopt;
}

nlohmann::json flowtable_summary(const io::CoupledScene& s, const std::vector<FlowTableOutcome>& tests,
                                 const FlowTableRunInfo& info) {
  using nlohmann::json;
  json j = summary_head(s, info, {{"diameter", "mm"}, {"rest", "min after mixing"}});
  j["geometry"] = {{"cone_top_diameter_mm", s.cone.top_diameter_m * 1e3},
                   {"cone_bottom_diameter_mm", s.cone.bottom_diameter_m * 1e3},
                   {"cone_height_mm", s.cone.height_m * 1e3},
                   {"collar_height_mm", info.collar_height_mm},
                   {"settled_top_mm", info.settled_top_mm},
                   {"lift_speed_mm_per_s", s.cone.lift_speed_m_per_s * 1e3},
                   {"table_diameter_mm", s.table.diameter_m * 1e3}};
  j["drops"] = {{"count", s.drops.count}, {"height_mm", s.drops.height_m * 1e3}, {"period_s", s.drops.period_s}};
  j["measurement"] = {{"rule", "mean of the deposit's extents along x and y; strays farther than "
                               "stray_gap_factor mean diameters from the deposit ignored"},
                      {"stray_gap_factor", s.spread.stray_gap_factor},
                      {"kinetic_energy_ratio", s.spread.kinetic_energy_ratio},
                      {"min_s", s.spread.min_s},
                      {"max_s", s.spread.max_s},
                      {"steady_s", s.spread.steady_s},
                      {"steady_mm", s.spread.steady_mm}};
  json list = json::array();
  for (const FlowTableOutcome& o : tests) {
    json t = to_json(o);
    const std::optional<double> paper = table1_diameter_mm(s.series, o.rest_min);
    t["table1_diameter_mm"] = paper ? json(*paper) : json(nullptr);
    t["dir"] = flowtable_test_dir_name(o.rest_min);
    list.push_back(t);
  }
  j["tests"] = list;
  if (tests.size() == 1) {
    j["rest_min"] = tests.front().rest_min;
    j["spread_diameter_mm"] = tests.front().spread_diameter_mm;
    j["diameters_mm"] = {tests.front().diameters_mm[0], tests.front().diameters_mm[1]};
  }
  return j;
}

namespace {

// ---- the section "flowtable" of a test's checkpoint --------------------------------------------

struct SavedTest {
  FlowTableProgress progress;
  CoupledSampleState sample;
  std::vector<double> local_shear;
  FlowTableRunInfo info;
};

double attr(const H5::Group& g, const char* name) { return io::read_number_attribute(g, name); }
void put(H5::Group& g, const char* name, double v) { io::write_attribute(g, name, v); }

nlohmann::json row_json(const FlowTableRow& r) {
  const std::vector<std::string> c = flowtable_row_columns();
  const std::vector<double> v = flowtable_row_values(r);
  nlohmann::json j;
  for (std::size_t k = 0; k < c.size(); ++k) j[c[k]] = v[k];
  return j;
}

// the fields of the last row that outcome() reads
FlowTableRow row_from_json(const nlohmann::json& j) {
  FlowTableRow r;
  r.phase = static_cast<FlowPhase>(j.at("phase").get<double>());
  r.t_since_lift_s = j.at("t_since_lift_s");
  r.spread.diameter_m = j.at("spread_diameter_mm").get<double>() * 1e-3;
  r.spread.diameters_m = {j.at("diameter_x_mm").get<double>() * 1e-3, j.at("diameter_y_mm").get<double>() * 1e-3};
  r.spread.centre_m = {j.at("centre_x_mm").get<double>() * 1e-3, j.at("centre_y_mm").get<double>() * 1e-3};
  r.spread.deposit_particles = static_cast<std::size_t>(j.at("deposit_particles").get<double>());
  r.spread.strays = static_cast<std::size_t>(j.at("strays").get<double>());
  r.spread.height_m = j.at("deposit_height_mm").get<double>() * 1e-3;
  r.kinetic_energy_J = j.at("kinetic_energy_J");
  r.at_rest_threshold_J = j.at("at_rest_threshold_J");
  return r;
}

void write_section(H5::Group& g, const SavedTest& s) {
  write_sample_state(g, s.sample);
  const FlowTableProgress& r = s.progress;
  put(g, "phase", static_cast<double>(static_cast<int>(r.phase)));
  put(g, "lift_start_dem_s", r.lift_start_dem_s);
  put(g, "lift_height_m", r.lift_height_m);
  put(g, "start_step", static_cast<double>(r.start_step));
  put(g, "wall_s", r.wall_s);
  put(g, "still_since_s", r.stillness.since_s);
  put(g, "still_reference_x_mm", r.stillness.reference_mm[0]);
  put(g, "still_reference_y_mm", r.stillness.reference_mm[1]);
  io::write_text(g, "at_lift", to_json(r.at_lift).dump());
  io::write_text(g, "last_row", row_json(r.last).dump());
  io::write_dataset(g, "local_shear_by_id", s.local_shear);
  const FlowTableRunInfo& i = s.info;
  write_settle_fields(g, i.settling, i.settle_from_cache);
  put(g, "run_wall_s", i.wall_s);
}

SavedTest read_section(const H5::Group& g) {
  SavedTest s;
  s.sample = read_sample_state(g);
  FlowTableProgress& r = s.progress;
  r.phase = static_cast<FlowPhase>(static_cast<int>(attr(g, "phase")));
  r.lift_start_dem_s = attr(g, "lift_start_dem_s");
  r.lift_height_m = attr(g, "lift_height_m");
  r.start_step = static_cast<std::uint64_t>(attr(g, "start_step"));
  r.wall_s = attr(g, "wall_s");
  if (g.attrExists("still_since_s")) {  // absent in checkpoints written before the rule
    r.stillness.since_s = attr(g, "still_since_s");
    r.stillness.reference_mm = {attr(g, "still_reference_x_mm"), attr(g, "still_reference_y_mm")};
  }
  r.at_lift = outcome_from_json(nlohmann::json::parse(io::read_text(g, "at_lift")));
  r.last = row_from_json(nlohmann::json::parse(io::read_text(g, "last_row")));
  s.local_shear = io::read_dataset(g, "local_shear_by_id");
  FlowTableRunInfo& i = s.info;
  i.settling = read_settle_fields(g, i.settle_from_cache);
  i.wall_s = attr(g, "run_wall_s");
  return s;
}

// A NaN/Inf in the DEM, seen by the session inside a unit: unwinds the unit.
struct RunFaulted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string read_file(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

FlowTableRunResult run_flow_table_run(const io::CoupledScene& scene_in, const FlowTableRunOptions& opt) {
  if (scene_in.test != io::CoupledTest::flow_table)
    throw io::InputError(scene_in.source_name, std::nullopt, "test", "expected test = \"flow-table\"");
  const auto wall0 = clock::now();
  io::CoupledScene scene = scene_in;
  if (opt.rest_min) scene.rest_min = *opt.rest_min;
  if (opt.threads) scene.threads = *opt.threads;
  if (scene.rest_min.empty())
    throw io::InputError(scene.source_name, std::nullopt, "rest_min", "expected at least one test time");
  auto log = [&](const std::string& line) {
    if (opt.log) opt.log(line);
  };
  FlowTableRunResult result;
  FlowTableRunInfo info;
  const CoupledSampleOptions so = coupled_sample_options_for(scene);
  const std::size_t tests = scene.rest_min.size();

  // a restart: the finished tests' outcomes, and the checkpoint of the one that was stopped,
  // must be readable and of this scene before anything is written
  std::vector<std::optional<FlowTableOutcome>> finished(tests);
  std::optional<io::DemCheckpoint> ck;
  std::optional<SavedTest> saved;
  int ck_test = -1;
  fs::path ck_file;
  double wall_before = 0.0;
  if (opt.restart_from) {
    if (!opt.dir) throw io::InputError("--restart", std::nullopt, "restart", "a restart needs an output directory");
    for (std::size_t k = 0; k < tests; ++k) {
      const fs::path d = *opt.restart_from / flowtable_test_dir_name(scene.rest_min[k]);
      if (fs::exists(d / "outcome.json")) {
        const nlohmann::json j = nlohmann::json::parse(read_file(d / "outcome.json"));
        if (j.value("scene_text", std::string()) != scene.text)
          throw io::InputError((d / "outcome.json").string(), std::nullopt, "outcome",
                               "it was written for another scene text: restart with the scene the run was started with");
        finished[k] = outcome_from_json(j.at("outcome"));
        wall_before = std::max(wall_before, j.value("run_wall_s", 0.0));
        continue;
      }
      if (ck_test < 0 && fs::exists(d / "checkpoint.h5")) {
        ck_file = d / "checkpoint.h5";
        ck = io::read_dem_checkpoint(ck_file);
        if (ck->meta.scene_text != scene.text)
          throw io::InputError(ck_file.string(), std::nullopt, "checkpoint",
                               "it was written for another scene text (" + ck->meta.scene_source +
                                   "): restart with the scene the run was started with");
        if (std::find(ck->sections.begin(), ck->sections.end(), section_name) == ck->sections.end())
          throw io::InputError(ck_file.string(), std::nullopt, "checkpoint",
                               "it is not the checkpoint of a flow-table run (no section 'flowtable')");
        io::read_checkpoint_section(ck_file, section_name, [&](const H5::Group& g) { saved = read_section(g); });
        ck_test = static_cast<int>(k);
        wall_before = std::max(wall_before, saved->info.wall_s);
      }
    }
    if (ck_test < 0 && std::none_of(finished.begin(), finished.end(), [](const auto& o) { return o.has_value(); }))
      throw io::InputError(opt.restart_from->string(), std::nullopt, "restart",
                           "no flow-table test of this scene's test times was found there (rest-<t>min/checkpoint.h5 or outcome.json)");
  }

  // the settled fill, once: later test times restore it into their fresh worlds
  std::optional<dem::WorldCheckpoint> settled;
  auto settle_or_restore = [&](dem::World& w) -> SettleResult {
    if (settled) {
      w.restore(*settled);
      return info.settling;
    }
    log("settling " + std::to_string(w.particles().size()) + " particles in the cone (dt = " + g(w.dt_s()) +
        " s, limited by the " + w.time_step().limited_by + ")");
    int checks = 0;
    const CachedSettle c = settle_with_cache(w, scene, log, [&](double t, double e, double thr) {
      if (++checks % 10 == 0)
        log("  settle t = " + g(t) + " s, E_kin = " + g(e) + " J (at rest below " + g(thr) + " J)");
    });
    settled = w.checkpoint();
    info.settling = c.result;
    info.settle_from_cache = c.from_cache;
    return c.result;
  };

  for (std::size_t k = 0; k < tests; ++k) {
    const double rest_min = scene.rest_min[k];
    const std::string name = flowtable_test_dir_name(rest_min);
    if (finished[k]) {
      if (opt.dir && opt.restart_from && fs::absolute(*opt.dir) != fs::absolute(*opt.restart_from)) {
        fs::create_directories(*opt.dir / name);
        fs::copy(*opt.restart_from / name, *opt.dir / name,
                 fs::copy_options::recursive | fs::copy_options::overwrite_existing);
      }
      result.tests.push_back(*finished[k]);
      log("rest " + g(rest_min) + " min: finished before the restart, spread " +
          g(finished[k]->spread_diameter_mm) + " mm");
      continue;
    }
    const bool resume = static_cast<int>(k) == ck_test;
    std::unique_ptr<FlowTableAssembly> a;
    if (resume) {
      a = assemble_flowtable(scene, [&](dem::World& w) -> SettleResult {
            if (const std::string why = dem::checkpoint_mismatch(w, ck->world); !why.empty())
              throw io::InputError(ck_file.string(), std::nullopt, "checkpoint",
                                   "it does not fit the scene's sample: " + why);
            w.restore(ck->world);
            return saved->info.settling;
          }, so);
      info.settling = saved->info.settling;
      info.settle_from_cache = saved->info.settle_from_cache;
    } else {
      a = assemble_flowtable(scene, settle_or_restore, so);
    }
    dem::World& world = *a->world;
    CoupledSample& sample = *a->coupling.sample;
    FlowTableTest test(scene, sample, a->walls, static_cast<int>(k), rest_min);
    if (resume) {
      if (ck->extensions.bonds) a->coupling.bonds->restore(world, *ck->extensions.bonds);
      if (ck->extensions.clumps) a->coupling.clumps->restore(world, *ck->extensions.clumps);
      sample.restore(saved->sample, saved->local_shear);
      test.restore(saved->progress);
      log("restart from " + ck_file.string() + ": rest " + g(rest_min) + " min, phase " +
          to_string(saved->progress.phase) + ", DEM step " + std::to_string(world.step_count()));
    }
    info.particles = world.particles().size();
    info.threads = world.threads();
    info.collar_height_mm = a->geometry.collar_height_m * 1e3;
    if (!resume && k == 0) info.settled_top_mm = sample_top_m(world) * 1e3;

    // outputs (with a directory): the DEM's files, the spread's series, checkpoints
    std::unique_ptr<io::DemOutput> out;
    std::unique_ptr<io::BondsClumpsSnapshotHook> hook;
    std::unique_ptr<DemRunSession> session;
    const fs::path test_dir = opt.dir ? *opt.dir / name : fs::path();
    if (opt.dir) {
      io::DemOutputInfo oi;
      oi.scene_text = scene.text;
      oi.scene_source = scene.source_name;
      oi.scene_name = scene.name + " (" + name + ")";
      oi.extra_series = {{"flowtable", flowtable_row_columns()}};
      try {
        out = resume ? std::make_unique<io::DemOutput>(test_dir, world, oi, ck->output, ck_file.parent_path())
                     : std::make_unique<io::DemOutput>(test_dir, world, oi);
      } catch (const io::DirectoryBusy& e) {
        throw io::InputError(test_dir.string(), std::nullopt, "output-dir", e.what());
      }
      hook = std::make_unique<io::BondsClumpsSnapshotHook>(a->coupling.bonds.get(), a->coupling.clumps.get());
      out->add_hook(hook.get());
      DemSchedule schedule;
      schedule.record_every = resume ? ck->meta.record_every : test.macro_steps_now();
      schedule.snapshot_every = std::max<std::uint64_t>(
          1, static_cast<std::uint64_t>(std::llround(scene.output.snapshot_every_s / world.dt_s())));
      if (resume) schedule.snapshot_every = ck->meta.snapshot_every;
      schedule.resumed = resume;
      DemCheckpointPlan plan;
      plan.file = test_dir / "checkpoint.h5";
      plan.meta.scene_text = scene.text;
      plan.meta.scene_source = scene.source_name;
      plan.meta.scene_name = scene.name;
      plan.meta.record_every = schedule.record_every;
      plan.meta.snapshot_every = schedule.snapshot_every;
      plan.bonds = a->coupling.bonds.get();
      plan.clumps = a->coupling.clumps.get();
      plan.sections.push_back({section_name, [&](H5::Group& gr) {
                                 SavedTest s;
                                 s.progress = test.progress();
                                 s.sample = sample.state();
                                 s.local_shear = sample.local_shear_by_id();
                                 s.info = info;
                                 s.info.wall_s = wall_before + seconds_since(wall0);
                                 write_section(gr, s);
                               }});
      session = std::make_unique<DemRunSession>(world, *out, schedule, plan);
      sample.set_stepper([&](std::uint64_t n) {
        if (session->advance_to(world.step_count() + n) == DemAdvance::faulted)
          throw RunFaulted(session->result().run.fault_message);
      });
      result.checkpoint = plan.file;
    }
    if (resume) ck.reset();

    const double interval = scene.output.checkpoint_interval_s;
    auto last_checkpoint = clock::now();
    double last_log = -inf;
    try {
      while (!test.finished()) {
        if (opt.stop_requested && *opt.stop_requested) {
          if (session) session->stop();
          result.interrupted = true;
          return result;
        }
        const FlowTableRow row = test.next();
        if (out) out->record(1, flowtable_row_values(row));
        if (row.phase == FlowPhase::rest)
          log("rest " + g(rest_min) + " min: x_f " + g(row.macro.x_f) + ", x_h " + g(row.macro.x_h) + ", " +
              std::to_string(row.macro.bonds) + " bonds, " + std::to_string(row.macro.clumps) +
              " clumps; the cone rises " + g(test.progress().lift_height_m * 1e3) + " mm at " +
              g(scene.cone.lift_speed_m_per_s * 1e3) + " mm/s");
        else if (row.t_since_lift_s - last_log >= 0.25 || test.finished()) {
          last_log = row.t_since_lift_s;
          log("rest " + g(rest_min) + " min, " + to_string(row.phase) + " t = " + g(row.t_since_lift_s) +
              " s: spread " + g(row.spread.diameter_m * 1e3) + " mm (" + g(row.spread.diameters_m[0] * 1e3) +
              " x " + g(row.spread.diameters_m[1] * 1e3) + "), E_kin " + g(row.kinetic_energy_J) +
              " J (rest below " + g(row.at_rest_threshold_J) + "), x_f " + g(row.macro.x_f) + ", bonds " +
              std::to_string(row.macro.bonds));
        }
        if (opt.after_unit && !opt.after_unit(row)) {
          if (session) session->stop();
          result.interrupted = true;
          return result;
        }
        if (session && interval > 0.0 && seconds_since(last_checkpoint) >= interval) {
          session->checkpoint();
          last_checkpoint = clock::now();
        }
      }
    } catch (const RunFaulted& e) {
      result.faulted = true;
      result.fault_message = e.what();
      return result;
    }
    const FlowTableOutcome o = test.outcome();
    result.tests.push_back(o);
    info.dt_s = world.dt_s();
    log("rest " + g(rest_min) + " min: spread " + g(o.spread_diameter_mm) + " mm (" + g(o.diameters_mm[0]) +
        " x " + g(o.diameters_mm[1]) + " mm; " + std::to_string(o.strays) + " strays), " +
        (o.rest_criterion == "spread_steady"  ? "at rest (the spread unchanged for spread.steady_s)"
         : o.came_to_rest                     ? "at rest"
                                              : "NOT at rest (spread.max_s)") +
        " after " + g(o.dem_time_s) +
        " s of DEM time, " + std::to_string(o.dem_steps) + " steps, " + g(o.wall_s) + " s wall");
    if (session) {
      session->checkpoint();
      session->finish();
      const nlohmann::json j = {{"scene_text", scene.text},
                                {"run_wall_s", wall_before + seconds_since(wall0)},
                                {"outcome", to_json(o)}};
      io::write_text_atomically(test_dir / "outcome.json", j.dump(2) + "\n");
    }
  }
  result.finished = true;
  info.wall_s = wall_before + seconds_since(wall0);
  result.info = info;
  if (opt.dir) {
    result.summary = *opt.dir / "summary.json";
    io::write_text_atomically(result.summary, flowtable_summary(scene, result.tests, info).dump(2) + "\n");
  }
  return result;
}

std::vector<FlowTableOutcome> run_flow_table(const io::CoupledScene& scene, const FlowTableRunOptions& options) {
  const FlowTableRunResult r = run_flow_table_run(scene, options);
  if (r.faulted) throw FlowTableStopped("the flow-table run faulted: " + r.fault_message);
  if (r.interrupted) throw FlowTableStopped("the flow-table run was stopped before its end");
  return r.tests;
}

}  // namespace thixodem::driver
