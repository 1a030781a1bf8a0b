// The population ODE (audit A4) with CVODE BDF + analytic Jacobian: P7, P8, D7, the no-
// reflocculation variant, the Jacobian against finite differences, the integrator's contract.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "helpers.hpp"
#include "kinetics/population_rhs.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"
#include "kinetics/work_precision.hpp"

using namespace thixodem::kinetics;

namespace {
Schedule rest_from_mixing(double duration_s) {
  Schedule s;
  s.t_start_s = 0.0;
  s.segments.push_back(constant_segment(duration_s, 0.0, "rest"));
  return s;
}
}  // namespace

TEST_CASE("P7 consistent ODE at rest from mixing reproduces Eqs 1/3/4 (0.01 s to 30 min)") {
  for (int series = 1; series <= 3; ++series) {
    const Rates r = series_rates(series);
    PopulationOptions o;
    o.rtol = 1e-12;
    o.atol = 1e-16;
    o.closed_form_rests = false;  // the ODE itself, integrated by CVODE
    PopulationIntegrator ode(r, o);
    const std::vector<double> outputs{0.01, 0.1, 1.0, 10.0, 60.0, 300.0, 600.0, 1200.0, 1800.0};
    const PopulationResult res = ode.run(rest_from_mixing(1800.0), outputs);
    REQUIRE(res.samples.size() == outputs.size() + 1);  // start + outputs (1800 s = segment end)
    for (std::size_t i = 1; i < res.samples.size(); ++i) {
      const PopulationState& s = res.samples[i].state;
      const RestState e = rest_state(r, s.t_s);
      CHECK(rel_diff(s.x_f, e.x_f) <= 1e-8);
      CHECK(rel_diff(s.x_h, e.x_h) <= 1e-10);
      CHECK(rel_diff(s.x_d, e.x_d) <= 1e-6);
      CHECK(std::fabs(s.x_h + s.x_d + s.x_f - 1.0) <= 1e-12);
    }
    CHECK(res.stats.negative_clamps == 0);
  }
}

TEST_CASE("P8 consistent ODE under shear: S1, t0 = 10 min, 10 1/s, t* = 300 s") {
  Schedule s;
  s.t_start_s = 600.0;
  s.segments.push_back(constant_segment(300.0, 10.0));
  PopulationOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-16;
  const PopulationState f = integrate_population(paper_series(1), s, o).final_state();
  CHECK(f.x_f == Approx(0.947853656).epsilon(1e-7));
  CHECK(f.x_d == Approx(0.010479677).epsilon(1e-7));
  CHECK(f.x_h == Approx(0.041666667).epsilon(1e-7));
  CHECK(f.x_d_inert == 0.0);
}

TEST_CASE("P8 the rest segment from mixing and a closed-form start at t0 give the same shear result") {
  Schedule from_mixing;
  from_mixing.segments.push_back(constant_segment(600.0, 0.0, "rest"));
  from_mixing.segments.push_back(constant_segment(300.0, 10.0, "shear"));
  for (const bool closed_form_rests : {false, true}) {  // rest integrated by CVODE / closed form
    PopulationOptions o;
    o.rtol = 1e-11;
    o.atol = 1e-17;
    o.closed_form_rests = closed_form_rests;
    const PopulationResult res = integrate_population(paper_series(1), from_mixing, o);
    const PopulationState f = res.final_state();
    CHECK(f.x_f == Approx(0.947853656).epsilon(1e-7));
    CHECK(f.x_d == Approx(0.010479677).epsilon(1e-7));
    CHECK(res.stats.closed_form_segments == (closed_form_rests ? 1 : 0));
  }
}

TEST_CASE("A4 shear without reflocculation (inert pool) gives 0.7932, close to Eq 10's decay") {
  Schedule s;
  s.t_start_s = 600.0;
  s.segments.push_back(constant_segment(300.0, 10.0));
  PopulationOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-16;
  o.reflocculate = false;
  const PopulationState f = integrate_population(paper_series(1), s, o).final_state();
  CHECK(f.x_f == Approx(0.7932).margin(1e-4));
  CHECK(f.x_d_inert > 0.16);
  CHECK(f.x_h + f.x_d + f.x_f == Approx(1.0).margin(1e-12));
}

TEST_CASE("D7 viscometer protocol after 5 min rest (S1): 0.98549 -> 0.97483 -> 0.97181, x_d peak 4.33e-3") {
  const Schedule s = default_work_precision_schedule();  // 300 s rest + 9 levels of 30 s, γ̇ = 2ω
  REQUIRE(s.segments.size() == 10);
  for (const bool closed_form_rests : {true, false}) {
  PopulationOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-16;
  o.closed_form_rests = closed_form_rests;
  const PopulationResult res = integrate_population(paper_series(1), s, o);
  REQUIRE(res.samples.size() == 11);
  CHECK(res.samples[1].state.x_f == Approx(0.98549).margin(5e-6));
  CHECK(res.samples[6].state.x_f == Approx(0.97483).margin(5e-6));  // end of the 10 rpm level
  CHECK(res.samples[10].state.x_f == Approx(0.97181).margin(5e-6));
  double peak = 0.0;
  for (std::size_t i = 1; i < res.samples.size(); ++i) peak = std::max(peak, res.samples[i].state.x_d);
  CHECK(peak == Approx(4.33e-3).margin(5e-6));
  CHECK(res.samples[6].shear_rate_per_s == Approx(2.0 * 2.0 * std::numbers::pi * 10.0 / 60.0));
  }
}

TEST_CASE("analytic Jacobian equals a finite-difference Jacobian of the RHS") {
  // y = (x_h, x_d, x_f, x_i). Central differences; a pool that is exactly 0 sits on the kink of
  // x⁺ and the Jacobian takes the branch x ≤ 0 there, so that column uses a backward difference.
  const Rates r = series_rates(1);
  const Segment shear = constant_segment(100.0, 10.0);
  struct Case { double y[4]; bool refloc; HydrationDraw draw; double kappa_scale; };
  const Case cases[] = {
      {{0.0277, 3.1e-4, 0.9720, 0.0}, true, HydrationDraw::flocculated, 1.0},
      {{0.0416, 0.0105, 0.9479, 0.0}, true, HydrationDraw::proportional, 1.0},
      {{0.0416, 2e-4, 0.7982, 0.16}, false, HydrationDraw::flocculated, 1.0},
      {{0.05, 0.2, 0.45, 0.3}, false, HydrationDraw::proportional, 1000.0},
      {{0.0, 0.95, 0.05, 0.0}, true, HydrationDraw::flocculated, 1.0},            // stiff start
      {{0.99995, 4e-5, 1e-5, 0.0}, true, HydrationDraw::flocculated, 1.0},        // flocs running out
      {{0.99995, 4e-5, 1e-6, 1e-5}, false, HydrationDraw::flocculated, 1.0},      // switch of the draw
      {{1.0 - 3e-6, 1e-6, 1e-6, 1e-6}, false, HydrationDraw::flocculated, 1.0},   // saturation
      {{1.0 - 3e-7, 1e-7, 1e-7, 1e-7}, true, HydrationDraw::proportional, 1.0},   // saturation
  };
  constexpr int n = population_dim;
  for (const Case& cs : cases) {
    PopulationRhsData d;
    d.beta_per_s = r.beta_per_s;
    d.aN_per_s = r.aN_per_s;
    d.kappa_over_cos = r.kappa_over_cos * cs.kappa_scale;
    d.reflocculate = cs.refloc;
    d.proportional_draw = cs.draw == HydrationDraw::proportional;
    d.segment = &shear;
    d.segment_start_s = 0.0;
    double J[n * n];
    population_jacobian(d, 10.0, cs.y, J);
    double Jmax = 0.0;
    for (const double v : J) Jmax = std::max(Jmax, std::fabs(v));
    for (int j = 0; j < n; ++j) {
      double yp[n], ym[n];
      for (int k = 0; k < n; ++k) yp[k] = ym[k] = cs.y[k];
      const double h = 1e-7 * std::max(std::fabs(cs.y[j]), 1e-12);
      const bool backward = cs.y[j] == 0.0;
      if (!backward) yp[j] += h;
      ym[j] -= h;
      double fp[n], fm[n];
      population_rhs(d, 10.0, yp, fp);
      population_rhs(d, 10.0, ym, fm);
      for (int i = 0; i < n; ++i) {
        const double fd = (fp[i] - fm[i]) / (backward ? h : 2.0 * h);
        // Truncation (relative) plus the rounding noise of the difference quotient.
        const double noise = 8.0 * 2.2e-16 * std::max(std::fabs(fp[i]), std::fabs(fm[i])) / h;
        const double tol = 1e-5 * std::max(std::fabs(J[i * n + j]), std::fabs(fd)) + noise;
        INFO("y=(" << cs.y[0] << "," << cs.y[1] << "," << cs.y[2] << "," << cs.y[3] << ") i=" << i
                   << " j=" << j << " J=" << J[i * n + j] << " fd=" << fd << " tol=" << tol);
        CHECK(std::fabs(J[i * n + j] - fd) <= tol);
      }
    }
    // Conservation: every column of the Jacobian sums to 0 (the RHS sums to 0 identically).
    for (int j = 0; j < n; ++j) {
      double col = 0.0;
      for (int i = 0; i < n; ++i) col += J[i * n + j];
      CHECK(std::fabs(col) <= 1e-12 * std::max(Jmax, 1.0));
    }
    double f[n];
    population_rhs(d, 10.0, cs.y, f);
    const double fmax = std::max({std::fabs(f[0]), std::fabs(f[1]), std::fabs(f[2]), std::fabs(f[3])});
    CHECK(std::fabs(f[0] + f[1] + f[2] + f[3]) <= 4e-16 * fmax);
  }
}

TEST_CASE("PopulationIntegrator reuse: repeated runs give bit-identical results and stats") {
  const Rates r = series_rates(2);
  const Schedule s = default_work_precision_schedule();
  PopulationIntegrator ode(r, PopulationOptions{});
  const PopulationResult a = ode.run(s);
  const PopulationState fast = ode.final_state(s);
  const PopulationResult b = ode.run(s);
  REQUIRE(a.samples.size() == b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    CHECK(a.samples[i].state.x_f == b.samples[i].state.x_f);
    CHECK(a.samples[i].state.x_d == b.samples[i].state.x_d);
  }
  CHECK(fast.x_f == a.final_state().x_f);
  CHECK(a.stats.steps == b.stats.steps);
  CHECK(a.stats.steps > 0);
  CHECK(a.stats.rhs_evals > 0);
  CHECK(a.stats.jac_evals > 0);
  CHECK(a.stats.reinits == 9);               // the 9 shear levels
  CHECK(a.stats.closed_form_segments == 1);  // the 300 s rest
  CHECK(a.stats.closed_form_fallbacks == 0);
  // A different parameter set on the same integrator object.
  ode.set_rates(series_rates(3));
  const PopulationState s3 = ode.final_state(s);
  PopulationIntegrator fresh(series_rates(3), PopulationOptions{});
  CHECK(s3.x_f == fresh.final_state(s).x_f);
}

TEST_CASE("outputs: start, requested times (sorted, merged with boundaries) and every segment end") {
  Schedule s;
  s.t_start_s = 60.0;
  s.segments.push_back(constant_segment(30.0, 0.0, "rest"));
  s.segments.push_back(constant_segment(30.0, 5.0, "shear"));
  const std::vector<double> outputs{100.0, 70.0, 90.0, 60.0, 120.0};
  const PopulationResult res = integrate_population(paper_series(1), s, PopulationOptions{}, outputs);
  std::vector<double> times;
  for (const auto& smp : res.samples) times.push_back(smp.state.t_s);
  CHECK(times == std::vector<double>{60.0, 70.0, 90.0, 100.0, 120.0});
  CHECK(res.samples[0].segment == -1);
  CHECK(res.samples[2].segment == 0);
  CHECK(res.samples[3].segment == 1);
  CHECK(res.samples[3].shear_rate_per_s == 5.0);
  // The start sample is the rest closed form at t_start.
  const RestState e = rest_state(series_rates(1), 60.0);
  CHECK(res.samples[0].state.x_f == e.x_f);
}

TEST_CASE("bad schedules are rejected: zero/negative durations, negative shear, outputs outside") {
  PopulationIntegrator ode(series_rates(1), PopulationOptions{});
  Schedule s;
  s.segments.push_back(constant_segment(0.0, 1.0));
  CHECK_THROWS_AS(ode.run(s), std::invalid_argument);
  s.segments = {constant_segment(-5.0, 1.0)};
  CHECK_THROWS_AS(ode.run(s), std::invalid_argument);
  s.segments = {constant_segment(5.0, -1.0)};
  CHECK_THROWS_AS(ode.run(s), std::invalid_argument);
  s.segments = {constant_segment(5.0, 1.0)};
  const std::vector<double> outside{10.0};
  CHECK_THROWS_AS(ode.run(s, outside), std::invalid_argument);
  s.t_start_s = -1.0;
  CHECK_THROWS_AS(ode.run(s), std::invalid_argument);
  // An empty schedule is just the start state.
  Schedule empty;
  empty.t_start_s = 600.0;
  const PopulationResult res = ode.run(empty);
  REQUIRE(res.samples.size() == 1);
  CHECK(res.samples[0].state.x_f == rest_state(series_rates(1), 600.0).x_f);
  PopulationOptions bad;
  bad.rtol = 0.0;
  CHECK_THROWS_AS(PopulationIntegrator(series_rates(1), bad), std::invalid_argument);
}

TEST_CASE("proportional hydration draw: x_h still follows Eq 1, dispersed pool pays its share") {
  PopulationOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-16;
  o.hydration_draw = HydrationDraw::proportional;
  Schedule s;
  s.t_start_s = 600.0;
  s.segments.push_back(constant_segment(300.0, 10.0));
  const PopulationState f = integrate_population(paper_series(1), s, o).final_state();
  CHECK(f.x_h == Approx(series_rates(1).beta_per_s * 900.0).epsilon(1e-9));
  // Dispersed particles hydrate too, so fewer of them are left than with the flocculated draw.
  o.hydration_draw = HydrationDraw::flocculated;
  const PopulationState g = integrate_population(paper_series(1), s, o).final_state();
  CHECK(f.x_d < g.x_d);
  CHECK(f.x_f > g.x_f);
  CHECK(std::fabs(f.x_d - g.x_d) < 1e-5);  // a small effect (β x_d t* ≈ 1e-7 scale)
}
