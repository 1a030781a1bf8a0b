#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "driver/viscometer_analysis.hpp"

using namespace thixodem::driver;

TEST_CASE("viscometer: the paper's protocol is 0.5 1 2.5 5 10 up and 5 2.5 1 0.5 down") {
  const auto p = paper_protocol();
  REQUIRE(p.size() == 9);
  const double rpm[] = {0.5, 1, 2.5, 5, 10, 5, 2.5, 1, 0.5};
  for (std::size_t k = 0; k < 9; ++k) {
    CHECK(p[k].rpm == rpm[k]);
    CHECK(p[k].direction == (k < 5 ? SweepDirection::up : SweepDirection::down));
  }
  const double bad[] = {1, 0.5};
  CHECK_THROWS_AS(up_down_protocol(bad), std::invalid_argument);
  const double zero[] = {0.0};
  CHECK_THROWS_AS(up_down_protocol(zero), std::invalid_argument);
  CHECK_THROWS_AS(up_down_protocol({}), std::invalid_argument);
}

TEST_CASE("viscometer: loop area of a synthetic loop against the trapezoids by hand") {
  // up: (0.5, 100) (1, 150) (2.5, 200) (5, 260) (10, 300) µN·m; down: 10→0.5 (300) 220 170 120 80
  const double up_t[] = {100, 150, 200, 260, 300}, down_t[] = {220, 170, 120, 80};
  std::vector<LevelResult> levels;
  const auto proto = paper_protocol();
  for (std::size_t k = 0; k < proto.size(); ++k) {
    LevelResult l;
    l.rpm = proto[k].rpm;
    l.direction = proto[k].direction;
    l.torque_Nm = (k < 5 ? up_t[k] : down_t[k - 5]) * 1e-6 * (k % 2 ? -1.0 : 1.0);  // sign-free
    levels.push_back(l);
  }
  // by hand (µN·m·rpm): up = 0.5·(100+150)/2 + 1.5·(150+200)/2 + 2.5·(200+260)/2 + 5·(260+300)/2
  //                        = 62.5 + 262.5 + 575 + 1400 = 2300
  //                    down = 0.5·(80+120)/2 + 1.5·(120+170)/2 + 2.5·(170+220)/2 + 5·(220+300)/2
  //                        = 50 + 217.5 + 487.5 + 1300 = 2055
  const LoopAreas a = loop_areas(levels);
  CHECK(a.up_Nm_rpm == Approx(2300e-6).epsilon(1e-12));
  CHECK(a.down_Nm_rpm == Approx(2055e-6).epsilon(1e-12));
  CHECK(a.loop_Nm_rpm == Approx(245e-6).epsilon(1e-10));
  CHECK(a.loop_grids == Approx(245.0 / 25.0).epsilon(1e-10));
}

TEST_CASE("viscometer: steadiness waits for the strain, then for the drift to fall below the tolerance") {
  SteadyCriterion c;
  c.min_angle_rad = 0.2;
  c.window_angle_rad = 0.3;  // three time constants of the relaxation below
  c.rel_tol = 0.02;          // then the window's mean is within about 1.6 % of the limit
  const double omega = 1.0;  // rad/s: angle = t
  LevelTorqueSeries s(omega, c);
  // a torque that relaxes exponentially to 1 mN·m (time constant 0.1 s) plus a small ripple
  double t = 0.0;
  bool was_steady_early = false;
  while (!s.steady() && t < 5.0) {
    t += 0.002;
    s.add(t, 1e-3 * (1.0 - std::exp(-t / 0.1)) + 1e-6 * std::sin(200.0 * t));
    if (t < 0.5 && s.steady()) was_steady_early = true;
  }
  CHECK_FALSE(was_steady_early);  // not before min_angle + window = 0.5 rad
  REQUIRE(s.steady());
  CHECK(s.window_s() > 0.5);
  CHECK(s.window_s() < 1.0);
  CHECK(s.mean_Nm() == Approx(1e-3).epsilon(0.03));
  CHECK(s.std_Nm() < 5e-5);
}

TEST_CASE("viscometer: a level whose torque keeps drifting ends at max_window_s, reported not steady") {
  SteadyCriterion c;
  c.window_angle_rad = 0.1;
  c.rel_tol = 0.01;
  c.max_window_s = 1.0;
  LevelTorqueSeries s(1.0, c);
  double t = 0.0;
  while (!s.done()) {
    t += 0.01;
    s.add(t, 1e-3 * t);  // a ramp: the halves of any window differ by ~t/window·… > 1 %
  }
  CHECK(s.time_is_up());
  CHECK_FALSE(s.steady());
  CHECK(s.window_s() == Approx(1.0).margin(0.011));
}

TEST_CASE("viscometer: a loop without an up curve or with unordered speeds is refused") {
  std::vector<LevelResult> none;
  CHECK_THROWS_AS(loop_areas(none), std::invalid_argument);
  std::vector<LevelResult> bad(2);
  bad[0].rpm = 2;
  bad[1].rpm = 1;
  CHECK_THROWS_AS(loop_areas(bad), std::invalid_argument);
}

namespace {
// A stationary AR(1) torque: mean m, relative standard deviation sd_rel, correlation
// exp(-Δθ/θ_c) between samples Δθ apart (the sheared bed's stick–slip noise, in miniature).
struct Ar1Torque {
  double m, sd_rel, phi;
  std::mt19937_64 rng;
  std::normal_distribution<double> n{0.0, 1.0};
  double x = 0.0;
  Ar1Torque(double mean, double sd, double dtheta, double theta_c, std::uint64_t seed)
      : m(mean), sd_rel(sd), phi(std::exp(-dtheta / theta_c)), rng(seed) { x = n(rng); }
  double next() {
    x = phi * x + std::sqrt(1.0 - phi * phi) * n(rng);
    return m * (1.0 + sd_rel * x);
  }
};
SteadyCriterion sem_criterion() {
  SteadyCriterion c;
  c.test = SteadyTest::sem;
  c.min_angle_rad = 0.5;
  c.window_angle_rad = 0.2;
  c.batch_angle_rad = 0.2;  // 4 × the noise's correlation angle below
  c.min_batches = 10;
  c.rel_tol = 0.02;
  return c;
}
}  // namespace

TEST_CASE("viscometer: the standard-error test's error bar covers the true mean of correlated noise") {
  // 400 levels of AR(1) noise (20 % sd, correlation angle 0.05 rad, one sample per 0.005 rad):
  // the level's mean ± 2 standard errors must hold the true mean about 95 % of the time, and
  // the estimated standard error must agree with the spread of the means over the levels.
  const double omega = 2.0, dtheta = 0.005, true_mean = 4e-3;
  int covered = 0, levels = 0;
  double sum_se2 = 0.0, sum_err2 = 0.0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    Ar1Torque noise(true_mean, 0.2, dtheta, 0.05, seed);
    LevelTorqueSeries s(omega, sem_criterion());
    double t = 0.0;
    while (!s.steady() && t < 100.0) {
      t += dtheta / omega;
      s.add(t, noise.next());
    }
    REQUIRE(s.steady());
    const double se = s.sem_Nm();
    REQUIRE(std::isfinite(se));
    CHECK(se <= 0.02 * s.mean_Nm() * (1.0 + 1e-12));
    ++levels;
    covered += std::abs(s.mean_Nm() - true_mean) <= 2.0 * se;
    sum_se2 += se * se;
    sum_err2 += (s.mean_Nm() - true_mean) * (s.mean_Nm() - true_mean);
  }
  CHECK(static_cast<double>(covered) / levels > 0.88);
  // the error's root mean square against the standard errors' (a sequential test stops a little
  // early on a low estimate, so the errors run somewhat larger than the estimates)
  CHECK(std::sqrt(sum_err2 / sum_se2) > 0.8);
  CHECK(std::sqrt(sum_err2 / sum_se2) < 1.4);
}

TEST_CASE("viscometer: the standard-error test discards the warm-up and waits for its batches") {
  const SteadyCriterion c = sem_criterion();
  const double omega = 1.0;  // angle = t
  LevelTorqueSeries s(omega, c);
  CHECK(std::isnan(s.sem_Nm()));
  double t = 0.0;
  bool early = false;
  while (!s.steady() && t < 10.0) {
    t += 0.001;
    // a start 10 × too high that lasts the warm-up, then a constant torque with a small ripple
    s.add(t, t <= c.min_angle_rad ? 1e-2 : 1e-3 * (1.0 + 1e-3 * std::sin(997.0 * t)));
    if (t < c.min_angle_rad + 10 * c.batch_angle_rad - 1e-6 && s.steady()) early = true;
    if (t > c.min_angle_rad + 0.05 && t < c.min_angle_rad + 0.19) CHECK(std::isnan(s.sem_Nm()));
  }
  CHECK_FALSE(early);
  REQUIRE(s.steady());
  CHECK(s.window_s() == Approx(c.min_angle_rad + 10 * c.batch_angle_rad).margin(0.0015));
  CHECK(s.mean_Nm() == Approx(1e-3).epsilon(1e-4));  // nothing of the warm-up in it
  CHECK(s.sem_Nm() < 1e-8);
  const LevelTorqueSeries::Window w = s.window();
  CHECK(w.batches == 10);
  CHECK(w.begin_s == Approx(c.min_angle_rad));
  CHECK(w.end_s == Approx(c.min_angle_rad + 10 * c.batch_angle_rad));
}

TEST_CASE("viscometer: a drifting torque fails the standard-error test, and the drift test reports one over its window") {
  // a torque that falls linearly by half over 2 rad: its batch means spread far beyond 2 %
  SteadyCriterion c = sem_criterion();
  c.max_window_s = 2.0;
  LevelTorqueSeries s(1.0, c);
  double t = 0.0;
  while (!s.done()) {
    t += 0.002;
    s.add(t, 1e-3 * (1.0 - 0.25 * t));
  }
  CHECK(s.time_is_up());
  CHECK_FALSE(s.steady());
  CHECK(s.sem_Nm() > 0.02 * s.mean_Nm());
  // the drift test reports the standard error of its trailing window when it holds two batches
  SteadyCriterion d;
  d.window_angle_rad = 0.4;
  d.batch_angle_rad = 0.1;
  d.rel_tol = 0.5;
  LevelTorqueSeries r(1.0, d);
  Ar1Torque noise(1e-3, 0.2, 0.002, 0.01, 7);
  for (int k = 1; k <= 500; ++k) r.add(0.002 * k, noise.next());
  CHECK(r.window().batches == 4);
  CHECK(std::isfinite(r.sem_Nm()));
  CHECK(r.sem_Nm() > 0.0);
  d.batch_angle_rad = 0.0;  // none asked for
  LevelTorqueSeries q(1.0, d);
  for (int k = 1; k <= 500; ++k) q.add(0.002 * k, 1e-3);
  CHECK(std::isnan(q.sem_Nm()));
  SteadyCriterion bad = sem_criterion();
  bad.batch_angle_rad = 0.0;
  CHECK_THROWS_AS(LevelTorqueSeries(1.0, bad), std::invalid_argument);
}

TEST_CASE("viscometer: the whole-level test never ends a level early and says whether its error bar is within the tolerance") {
  SteadyCriterion c = sem_criterion();
  c.test = SteadyTest::whole;
  c.max_window_s = 5.0;
  LevelTorqueSeries s(1.0, c);
  SteadyCriterion e = sem_criterion();
  LevelTorqueSeries early(1.0, e);
  double t = 0.0;
  bool sem_done_at = false;
  while (!s.done()) {
    t += 0.001;
    const double x = 1e-3 * (1.0 + 1e-3 * std::sin(997.0 * t));
    s.add(t, x);
    early.add(t, x);
    if (early.done()) sem_done_at = true;
  }
  CHECK(sem_done_at);  // the sem test would have stopped long before
  CHECK(s.time_is_up());
  CHECK(s.window_s() == Approx(5.0).margin(0.0015));
  CHECK(s.steady());  // its standard error is far inside 2 %
  CHECK(s.mean_Nm() == Approx(1e-3).epsilon(1e-4));
  CHECK(s.window().batches == 22);  // (5 − 0.5 warm-up) / 0.2
}
