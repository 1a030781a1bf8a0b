#include "driver/viscometer_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace thixodem::driver {

const char* to_string(SweepDirection d) { return d == SweepDirection::up ? "up" : "down"; }
const char* to_string(SteadyTest t) {
  switch (t) {
    case SteadyTest::sem: return "sem";
    case SteadyTest::whole: return "whole";
    case SteadyTest::drift: break;
  }
  return "drift";
}

namespace {
// Sample times are sums of time steps: a batch boundary is compared with this relative slack.
constexpr double boundary_slack = 1e-9;
}  // namespace

std::vector<SpeedLevel> paper_protocol() {
  const double up[] = {0.5, 1.0, 2.5, 5.0, 10.0};
  return up_down_protocol(up);
}

std::vector<SpeedLevel> up_down_protocol(std::span<const double> up_rpm) {
  if (up_rpm.empty()) throw std::invalid_argument("the protocol needs at least one speed");
  for (std::size_t k = 0; k < up_rpm.size(); ++k) {
    if (!std::isfinite(up_rpm[k]) || up_rpm[k] <= 0.0)
      throw std::invalid_argument("every speed must be a finite number of rpm > 0");
    if (k > 0 && !(up_rpm[k] > up_rpm[k - 1]))
      throw std::invalid_argument("the up speeds must increase strictly");
  }
  std::vector<SpeedLevel> levels;
  for (double rpm : up_rpm) levels.push_back({rpm, SweepDirection::up});
  for (std::size_t k = up_rpm.size() - 1; k-- > 0;) levels.push_back({up_rpm[k], SweepDirection::down});
  return levels;
}

LevelTorqueSeries::LevelTorqueSeries(double omega_rad_s, SteadyCriterion criterion)
    : omega_(std::abs(omega_rad_s)), c_(criterion) {
  if (!(omega_ > 0.0) || !std::isfinite(omega_))
    throw std::invalid_argument("a level's rotor speed must be finite and non-zero");
  if (!(c_.window_angle_rad > 0.0) || !(c_.rel_tol > 0.0) || c_.min_angle_rad < 0.0 ||
      c_.max_window_s < 0.0)
    throw std::invalid_argument("steadiness: window angle and tolerance must be > 0");
  if (c_.batch_angle_rad < 0.0 || !std::isfinite(c_.batch_angle_rad) ||
      (c_.test != SteadyTest::drift && (!(c_.batch_angle_rad > 0.0) || c_.min_batches < 2)))
    throw std::invalid_argument("steadiness: the sem test needs a batch angle > 0 and at least 2 batches");
}

void LevelTorqueSeries::add(double t_s, double torque_Nm) {
  if (!t_.empty() && !(t_s > t_.back()))
    throw std::invalid_argument("torque samples must come in increasing time");
  t_.push_back(t_s);
  torque_.push_back(torque_Nm);
}

std::size_t LevelTorqueSeries::window_begin() const {
  if (t_.empty()) return 0;
  const double t_window = c_.window_angle_rad / omega_;
  const double t0 = t_.back() - t_window;
  return static_cast<std::size_t>(std::lower_bound(t_.begin(), t_.end(), t0) - t_.begin());
}

double LevelTorqueSeries::window_s() const { return t_.empty() ? 0.0 : t_.back(); }

bool LevelTorqueSeries::time_is_up() const {
  return c_.max_window_s > 0.0 && window_s() >= c_.max_window_s;
}

std::size_t LevelTorqueSeries::index_at(double t_s) const {
  return static_cast<std::size_t>(std::lower_bound(t_.begin(), t_.end(), t_s) - t_.begin());
}

LevelTorqueSeries::Window LevelTorqueSeries::window() const {
  Window w;
  w.end = t_.size();
  if (t_.empty()) return w;
  const double t_batch = c_.batch_angle_rad / omega_;
  if (c_.test == SteadyTest::drift) {  // batch angle 0: no standard error
    w.first = window_begin();
    w.batches = c_.batch_angle_rad > 0.0 ? static_cast<std::size_t>(std::floor(
                                               c_.window_angle_rad / c_.batch_angle_rad + boundary_slack))
                                         : 0;
    w.begin_s = t_.back() - c_.window_angle_rad / omega_;
    w.end_s = t_.back();
    return w;
  }
  const double t_warm = c_.min_angle_rad / omega_;
  const double full = (t_.back() - t_warm) / t_batch;
  w.begin_s = w.end_s = t_warm;
  if (!(full > 0.0)) {  // still in the warm-up: nothing averaged yet
    w.first = w.end = t_.size();
    return w;
  }
  w.batches = static_cast<std::size_t>(std::floor(full + boundary_slack));
  w.first = index_at(t_warm * (1.0 + boundary_slack) + boundary_slack * t_batch);
  w.end = index_at(t_warm + (static_cast<double>(w.batches) + boundary_slack) * t_batch);
  // a sample at the last full batch's end (within the slack) belongs to it
  while (w.end < t_.size() &&
         t_[w.end] <= t_warm + (static_cast<double>(w.batches) + boundary_slack) * t_batch)
    ++w.end;
  w.end = std::max(w.end, w.first);  // less than one batch after the warm-up: empty
  w.end_s = t_warm + static_cast<double>(w.batches) * t_batch;
  return w;
}

std::vector<double> LevelTorqueSeries::batch_means(std::size_t first, std::size_t end, double t_first_s) const {
  const double t_batch = c_.batch_angle_rad / omega_;
  std::vector<double> sum, count;
  for (std::size_t k = first; k < end; ++k) {
    // a sample closes the chunk of steps that ends at its time: the one at a boundary ends a batch
    const double j = std::ceil((t_[k] - t_first_s) / t_batch - boundary_slack) - 1.0;
    const std::size_t b = j > 0.0 ? static_cast<std::size_t>(j) : 0;
    if (b >= sum.size()) sum.resize(b + 1, 0.0), count.resize(b + 1, 0.0);
    sum[b] += torque_[k];
    count[b] += 1.0;
  }
  std::vector<double> means;
  for (std::size_t b = 0; b < sum.size(); ++b)
    if (count[b] > 0.0) means.push_back(sum[b] / count[b]);
  return means;
}

double LevelTorqueSeries::sem_Nm() const {
  const Window w = window();
  if (w.batches < 2 || w.end <= w.first) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> means = batch_means(w.first, w.end, w.begin_s);
  if (means.size() > w.batches) means.resize(w.batches);  // drift: the partial batch at the end
  if (means.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  double m = 0.0;
  for (double x : means) m += x;
  m /= static_cast<double>(means.size());
  double s = 0.0;
  for (double x : means) s += (x - m) * (x - m);
  const double n = static_cast<double>(means.size());
  return std::sqrt(s / (n - 1.0) / n);
}

bool LevelTorqueSeries::steady() const {
  if (t_.size() < 4) return false;
  if (c_.test != SteadyTest::drift) {  // sem, whole
    const Window w = window();
    if (w.batches < c_.min_batches || w.end - w.first < 4) return false;
    const double se = sem_Nm();
    return std::isfinite(se) && se <= c_.rel_tol * std::abs(mean_Nm());
  }
  const double turned = omega_ * t_.back();
  if (turned < c_.min_angle_rad + c_.window_angle_rad) return false;
  const std::size_t b = window_begin();
  const std::size_t n = t_.size() - b;
  if (n < 4) return false;
  const std::size_t mid = b + n / 2;
  double s1 = 0.0, s2 = 0.0;
  for (std::size_t k = b; k < mid; ++k) s1 += torque_[k];
  for (std::size_t k = mid; k < t_.size(); ++k) s2 += torque_[k];
  const double m1 = s1 / static_cast<double>(mid - b);
  const double m2 = s2 / static_cast<double>(t_.size() - mid);
  const double m = mean_Nm();
  return std::abs(m2 - m1) <= c_.rel_tol * std::abs(m);
}

double LevelTorqueSeries::mean_Nm() const {
  if (t_.empty()) return 0.0;
  Window w = window();
  if (w.end <= w.first) w = Window{0, t_.size(), 0};  // nothing averaged yet: every sample
  double s = 0.0;
  for (std::size_t k = w.first; k < w.end; ++k) s += torque_[k];
  return s / static_cast<double>(w.end - w.first);
}

double LevelTorqueSeries::std_Nm() const {
  Window w = window();
  if (w.end <= w.first) w = Window{0, t_.size(), 0};
  const std::size_t n = w.end - w.first;
  if (n < 2) return 0.0;
  const double m = mean_Nm();
  double s = 0.0;
  for (std::size_t k = w.first; k < w.end; ++k) s += (torque_[k] - m) * (torque_[k] - m);
  return std::sqrt(s / static_cast<double>(n - 1));
}

double trapezoid_area(std::vector<std::pair<double, double>> points) {
  std::sort(points.begin(), points.end());
  double a = 0.0;
  for (std::size_t k = 1; k < points.size(); ++k)
    a += 0.5 * (points[k].second + points[k - 1].second) * (points[k].first - points[k - 1].first);
  return a;
}

LoopAreas loop_areas(std::span<const LevelResult> levels) {
  std::vector<std::pair<double, double>> up, down;
  for (const LevelResult& l : levels)
    (l.direction == SweepDirection::up ? up : down).emplace_back(l.rpm, std::abs(l.torque_Nm));
  if (up.empty()) throw std::invalid_argument("a loop needs its up curve");
  for (std::size_t k = 1; k < up.size(); ++k)
    if (!(up[k].first > up[k - 1].first)) throw std::invalid_argument("the up speeds must increase");
  for (std::size_t k = 1; k < down.size(); ++k)
    if (!(down[k].first < down[k - 1].first)) throw std::invalid_argument("the down speeds must decrease");
  if (!down.empty() && !(down.front().first < up.back().first))
    throw std::invalid_argument("the down curve must start below the top speed");
  down.insert(down.begin(), up.back());  // the top level belongs to both curves
  LoopAreas a;
  a.up_Nm_rpm = trapezoid_area(up);
  a.down_Nm_rpm = trapezoid_area(down);
  a.loop_Nm_rpm = a.up_Nm_rpm - a.down_Nm_rpm;
  a.loop_grids = a.loop_Nm_rpm / paper_grid_Nm_rpm;
  return a;
}

}  // namespace thixodem::driver
