#include <catch2/catch.hpp>
#include <cmath>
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
