#include "driver/viscometer_run.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace thixodem::driver {
namespace {

constexpr double rpm_to_rad_s = 2.0 * std::numbers::pi / 60.0;
// Torque samples per macro step (the steadiness test's resolution).
constexpr std::uint64_t samples_per_macro_step = 20;

}  // namespace

std::vector<std::string> viscometer_row_columns() {
  return {"kind", "test", "level", "rest_min", "rpm", "dem_rpm", "direction_up", "t_s", "t_dem_s",
          "dem_window_s", "physical_s", "torque_Nm", "shear_rate_dem_per_s",
          "shear_rate_p90_per_s", "shear_rate_analytic_per_s", "shear_rate_kinetics_per_s",
          "strain_not_fitted", "x_h", "x_d", "x_f", "kinetics_negative_clamps",
          "target_clumped", "target_flocculated", "target_dispersed", "clumped", "flocculated",
          "dispersed", "clumped_excess", "unmet_flocculated", "bonds", "clumps", "bonds_made",
          "bonds_deleted", "bonds_broken_by_stress", "dispersed_by_stress", "bonds_refused", "clump_merges",
          "k_nt_N_per_m", "k_st_N_per_m", "dt_s", "dt_ratio"};
}

std::vector<double> viscometer_row_values(const ViscometerRow& r) {
  const MacroRecord& m = r.macro;
  auto d = [](auto x) { return static_cast<double>(x); };
  return {d(static_cast<int>(r.kind)), d(r.test), d(r.level), r.rest_min, r.rpm, r.dem_rpm,
          r.direction == SweepDirection::up ? 1.0 : 0.0, m.t_s, m.t_dem_s, m.dem_window_s,
          m.physical_s, r.torque_Nm, m.shear_rate_dem_per_s, m.shear_rate_p90_per_s,
          r.shear_rate_analytic_per_s, m.shear_rate_kinetics_per_s, d(m.strain_not_fitted),
          m.x_h, m.x_d, m.x_f, d(m.kinetics_negative_clamps), d(m.target_clumped),
          d(m.target_flocculated), d(m.target_dispersed), d(m.clumped), d(m.flocculated),
          d(m.dispersed), d(m.clumped_excess), d(m.unmet_flocculated), d(m.bonds), d(m.clumps),
          d(m.bonds_made), d(m.bonds_deleted), d(m.bonds_broken_by_stress), d(m.dispersed_by_stress), d(m.bonds_refused),
          d(m.clump_merges), m.k_nt_N_per_m, m.k_st_N_per_m, m.dt_s, m.dt_ratio};
}

ViscometerRun::ViscometerRun(const io::CoupledScene& scene, CoupledSample& sample,
                             std::size_t rotor_set)
    : scene_(scene), sample_(sample), rotor_(rotor_set),
      levels_(up_down_protocol(scene.protocol.up_rpm)) {
  steady_.test = scene.protocol.steady.test == "sem"     ? SteadyTest::sem
                 : scene.protocol.steady.test == "whole" ? SteadyTest::whole
                                                         : SteadyTest::drift;
  steady_.min_angle_rad = scene.protocol.steady.min_angle_rad;
  steady_.window_angle_rad = scene.protocol.steady.window_angle_rad;
  steady_.batch_angle_rad = scene.protocol.steady.batch_angle_rad;
  steady_.min_batches = static_cast<std::size_t>(scene.protocol.steady.min_batches);
  steady_.rel_tol = scene.protocol.steady.rel_tol;
  steady_.max_window_s = scene.protocol.steady.max_window_s;
  if (scene.rest_min.empty()) throw std::invalid_argument("a viscometer run needs at least one test time");
  const double test_min = static_cast<double>(levels_.size()) * scene.protocol.level_duration_s / 60.0;
  for (std::size_t k = 1; k < scene.rest_min.size(); ++k)
    if (scene.rest_min[k] < scene.rest_min[k - 1] + test_min - 1e-9)
      throw std::invalid_argument("test " + std::to_string(k + 1) + " at " +
                                  std::to_string(scene.rest_min[k]) + " min would start before test " +
                                  std::to_string(k) + " ends (" + std::to_string(test_min) + " min per test)");
}

double ViscometerRun::test_start_min(int k) const {
  return scene_.rest_min.at(static_cast<std::size_t>(k));
}

double ViscometerRun::omega_of(int level) const {
  return levels_.at(static_cast<std::size_t>(level)).rpm * rpm_to_rad_s;
}

double ViscometerRun::dem_rpm_of(int level) const {
  return std::max(levels_.at(static_cast<std::size_t>(level)).rpm, scene_.protocol.dem_min_rpm);
}

double ViscometerRun::dem_omega_of(int level) const { return dem_rpm_of(level) * rpm_to_rad_s; }

std::uint64_t ViscometerRun::macro_steps_now() const {
  const double dt = sample_.world().dt_s();
  return std::max<std::uint64_t>(samples_per_macro_step,
                                 static_cast<std::uint64_t>(std::llround(scene_.coupling.macro_step_s / dt)));
}

std::uint64_t ViscometerRun::sample_every_steps() const {
  return std::max<std::uint64_t>(1, macro_steps_now() / samples_per_macro_step);
}

ViscometerRow ViscometerRun::next() {
  if (p_.finished) throw std::logic_error("ViscometerRun::next: the run is finished");
  if (p_.level < 0) return rest_unit();
  if (p_.in_level) {  // the level's macro steps go on until the torque is steady or time is up
    LevelTorqueSeries s(dem_omega_of(p_.level), steady_);
    for (std::size_t k = 0; k < p_.level_t.size(); ++k) s.add(p_.level_t[k], p_.level_torque[k]);
    // the DEM never turns the rotor further than the level's physical duration does
    // (the last macro step's share is clamped to the duration left: the sum may miss it by an ulp)
    const bool turned_whole_level =
        p_.level_physical_s >= scene_.protocol.level_duration_s * (1.0 - 1e-12);
    if (s.done() || turned_whole_level) return level_end_unit();
  }
  return macro_unit();
}

ViscometerRow ViscometerRun::level_row(UnitKind kind) const {
  const SpeedLevel& L = levels_.at(static_cast<std::size_t>(p_.level));
  ViscometerRow row;
  row.kind = kind;
  row.test = p_.test;
  row.level = p_.level;
  row.rest_min = scene_.rest_min[static_cast<std::size_t>(p_.test)];
  row.rpm = L.rpm;
  row.dem_rpm = dem_rpm_of(p_.level);
  row.direction = L.direction;
  row.shear_rate_analytic_per_s = 2.0 * L.rpm * rpm_to_rad_s;
  return row;
}

ViscometerRow ViscometerRun::rest_unit() {
  ViscometerRow row;
  row.kind = UnitKind::rest;
  row.test = p_.test;
  row.rest_min = scene_.rest_min[static_cast<std::size_t>(p_.test)];
  const double start_s = 60.0 * test_start_min(p_.test);
  const double rest_s = start_s - sample_.population().t_s;
  if (rest_s < -1e-9)
    throw std::logic_error("ViscometerRun: the sample is past the start of test " + std::to_string(p_.test));
  sample_.world().set_wall_angular_speed(rotor_, 0.0);
  row.macro = rest_s > 0.0 ? sample_.rest(rest_s) : sample_.reclassify_now();
  p_.level = 0;
  p_.in_level = false;
  return row;
}

ViscometerRow ViscometerRun::macro_unit() {
  dem::World& w = sample_.world();
  const double omega = omega_of(p_.level), omega_dem = dem_omega_of(p_.level);
  if (!p_.in_level) {
    w.set_wall_angular_speed(rotor_, omega_dem);
    p_.in_level = true;
    p_.level_t.clear();
    p_.level_torque.clear();
    p_.level_macro_end_t.clear();
    p_.level_macro_rate.clear();
    p_.level_start_dem_s = w.time_s();
    p_.level_physical_s = 0.0;
  }
  const std::uint64_t n = macro_steps_now(), every = sample_every_steps();
  sample_.begin_macro_step();
  double torque_sum = 0.0;
  std::size_t torque_n = 0;
  for (std::uint64_t done = 0; done < n;) {
    const std::uint64_t chunk = std::min(every, n - done);
    sample_.step_dem(chunk);
    done += chunk;
    const dem::WallSetState& r = w.wall_state(rotor_);
    const double torque = r.torque.dot(w.wall_set(rotor_).motion.axis);
    p_.level_t.push_back(w.time_s() - p_.level_start_dem_s);
    p_.level_torque.push_back(torque);
    torque_sum += torque;
    ++torque_n;
  }
  // the kinetics advance by the physical time of the DEM's strain at the level's speed (the
  // DEM time itself when the DEM turns at the level's speed), within the level's duration
  const double dem_dt = static_cast<double>(n) * w.dt_s();
  const double strain_time = dem_dt * (omega_dem / omega);
  const double physical = std::clamp(scene_.protocol.level_duration_s - p_.level_physical_s, 0.0, strain_time);
  ViscometerRow row = level_row(UnitKind::macro_step);
  row.macro = sample_.end_macro_step(physical, omega / omega_dem);
  row.torque_Nm = torque_n > 0 ? torque_sum / static_cast<double>(torque_n) : 0.0;
  p_.level_physical_s += physical;
  p_.level_macro_end_t.push_back(w.time_s() - p_.level_start_dem_s);
  p_.level_macro_rate.push_back(row.macro.shear_rate_dem_per_s);
  return row;
}

ViscometerRow ViscometerRun::level_end_unit() {
  dem::World& w = sample_.world();
  const SpeedLevel& L = levels_.at(static_cast<std::size_t>(p_.level));
  const double omega = omega_of(p_.level), omega_dem = dem_omega_of(p_.level);
  LevelTorqueSeries s(omega_dem, steady_);
  for (std::size_t k = 0; k < p_.level_t.size(); ++k) s.add(p_.level_t[k], p_.level_torque[k]);
  // the level's shear rate: the macro steps that end inside the torque's averaging window
  const LevelTorqueSeries::Window win = s.window();
  const double slack = 1e-9 * s.window_s();
  double rate_sum = 0.0;
  std::size_t rate_n = 0;
  for (std::size_t k = 0; k < p_.level_macro_end_t.size(); ++k)
    if (p_.level_macro_end_t[k] > win.begin_s + slack && p_.level_macro_end_t[k] <= win.end_s + slack) {
      rate_sum += p_.level_macro_rate[k];
      ++rate_n;
    }
  if (rate_n == 0 && !p_.level_macro_rate.empty()) {
    rate_sum = p_.level_macro_rate.back();
    rate_n = 1;
  }
  const double rate = rate_n > 0 ? rate_sum / static_cast<double>(rate_n) : 0.0;

  LevelResult res;
  res.rpm = L.rpm;
  res.direction = L.direction;
  res.torque_Nm = std::abs(s.mean_Nm());
  res.torque_std_Nm = s.std_Nm();
  res.torque_sem_Nm = s.sem_Nm();
  res.dem_rpm = dem_rpm_of(p_.level);
  res.shear_rate_dem_per_s = rate;
  res.shear_rate_analytic_per_s = 2.0 * omega;
  res.dem_window_s = s.window_s();
  res.steady = s.steady();
  p_.levels_done.push_back(res);

  const double rest_of_level = std::max(0.0, scene_.protocol.level_duration_s - p_.level_physical_s);
  ViscometerRow row = level_row(UnitKind::level_end);
  row.torque_Nm = s.mean_Nm();
  row.macro = sample_.advance_kinetics(rest_of_level, rate);

  p_.in_level = false;
  p_.level_t.clear();
  p_.level_torque.clear();
  p_.level_macro_end_t.clear();
  p_.level_macro_rate.clear();
  ++p_.level;
  if (p_.level == static_cast<int>(levels_.size())) {  // the test is over
    w.set_wall_angular_speed(rotor_, 0.0);
    TestResult t;
    t.rest_min = scene_.rest_min[static_cast<std::size_t>(p_.test)];
    t.t_start_min = test_start_min(p_.test);
    t.levels = p_.levels_done;
    t.areas = loop_areas(t.levels);
    p_.tests_done.push_back(t);
    p_.levels_done.clear();
    ++p_.test;
    p_.level = -1;
    if (p_.test == static_cast<int>(scene_.rest_min.size())) p_.finished = true;
  }
  return row;
}

}  // namespace thixodem::driver
