// The closed-form rest segment (kinetics/rest_segment.hpp): exact solution of the population
// ODE at rest from any state, its validity check, and its use by PopulationIntegrator
// (PopulationOptions::closed_form_rests) with the fallback to CVODE.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "helpers.hpp"
#include "kinetics/rest_segment.hpp"
#include "kinetics/rest_state.hpp"

using namespace thixodem::kinetics;

namespace {

double max_diff(const PopulationState& a, const PopulationState& b) {
  return std::max({std::fabs(a.x_h - b.x_h), std::fabs(a.x_d - b.x_d), std::fabs(a.x_f - b.x_f),
                   std::fabs(a.x_d_inert - b.x_d_inert)});
}

// The same schedule with the rest segments in closed form and integrated by CVODE.
struct Pair {
  PopulationResult closed, ode;
};
Pair run_both(const Rates& r, PopulationOptions o, const Schedule& s, const std::vector<double>& outputs) {
  Pair p;
  o.closed_form_rests = true;
  p.closed = PopulationIntegrator(r, o).run(s, outputs);
  o.closed_form_rests = false;
  p.ode = PopulationIntegrator(r, o).run(s, outputs);
  return p;
}

}  // namespace

TEST_CASE("closed-form rest segment from the mixing state is Eqs 1/3/4, and it composes exactly") {
  for (int series = 1; series <= 3; ++series) {
    const Rates r = series_rates(series);
    const PopulationState mix = initial_population_state(r, 0.0);
    for (const double t : {1e-9, 0.185, 60.0, 600.0, 1800.0}) {
      const PopulationState c = rest_segment_state(r, HydrationDraw::flocculated, mix, t);
      const RestState e = rest_state(r, t);
      CHECK(std::fabs(c.x_h - e.x_h) <= 1e-16);
      CHECK(std::fabs(c.x_d - e.x_d) <= 2e-16);
      CHECK(std::fabs(c.x_f - e.x_f) <= 2e-16);
      CHECK(c.t_s == t);
    }
  }
  // An exact solution of an autonomous ODE composes: τ1 then τ2 equals τ1 + τ2; conservation.
  const Rates r = series_rates(1);
  PopulationState s0;
  s0.t_s = 900.0;
  s0.x_h = 0.0417;
  s0.x_d = 0.2 + 0.1;
  s0.x_d_inert = 0.1;
  s0.x_f = 1.0 - s0.x_h - s0.x_d;
  for (const HydrationDraw draw : {HydrationDraw::flocculated, HydrationDraw::proportional}) {
    const PopulationState a = rest_segment_state(r, draw, rest_segment_state(r, draw, s0, 7.5), 300.0);
    const PopulationState b = rest_segment_state(r, draw, s0, 307.5);
    CHECK(max_diff(a, b) <= 2e-16);
    CHECK(std::fabs(b.x_h + b.x_d + b.x_f - 1.0) <= 4e-16);
    CHECK(b.x_d_inert <= s0.x_d_inert);  // the inert pool only hydrates (proportional) or rests
  }
}

TEST_CASE("closed-form rest after shear equals CVODE (rtol 1e-13) to 1e-10, off the rest manifold") {
  // States far from Eqs 1/3/4: after moderate shear, after 1e3 1/s (x_d = 0.10), after κ×1000
  // (x_d = 0.90, x_f = 0.07), with the inert pool (no reflocculation), with the proportional
  // draw, at 35 °C; the rest follows the shear, outputs inside it from 1 µs to 600 s.
  struct Case { int series; double T_C, t0_s, shear_s, rate, kappa_scale; bool refloc; HydrationDraw draw; };
  const Case cases[] = {
      {1, 20.0, 600.0, 300.0, 10.0, 1.0, true, HydrationDraw::flocculated},
      {1, 20.0, 600.0, 120.0, 1000.0, 1.0, true, HydrationDraw::flocculated},
      {2, 20.0, 1200.0, 300.0, 100.0, 1.0, false, HydrationDraw::flocculated},
      {3, 35.0, 3000.0, 600.0, 10.0, 1.0, true, HydrationDraw::proportional},
      {1, 20.0, 600.0, 60.0, 1000.0, 1000.0, true, HydrationDraw::flocculated},
      {1, 20.0, 600.0, 60.0, 1000.0, 1000.0, false, HydrationDraw::proportional},
  };
  for (const Case& c : cases) {
    KineticParameters p = paper_series(c.series);
    p.T_C = c.T_C;
    p.kappa *= c.kappa_scale;
    const Rates r = derive_rates(p);
    Schedule s;
    s.t_start_s = c.t0_s;
    s.segments = {constant_segment(c.shear_s, c.rate, "shear"), constant_segment(600.0, 0.0, "rest")};
    const double t_rest = c.t0_s + c.shear_s;
    const std::vector<double> outputs{t_rest + 1e-6, t_rest + 1e-3, t_rest + 0.1, t_rest + 1.0,
                                      t_rest + 10.0, t_rest + 100.0};
    PopulationOptions o;
    o.rtol = 1e-13;
    o.atol = 1e-16;
    o.reflocculate = c.refloc;
    o.hydration_draw = c.draw;
    const Pair both = run_both(r, o, s, outputs);
    REQUIRE(both.closed.samples.size() == both.ode.samples.size());
    CHECK(both.closed.stats.closed_form_segments == 1);
    CHECK(both.closed.stats.closed_form_fallbacks == 0);
    CHECK(both.closed.stats.reinits == 1);
    CHECK(both.ode.stats.closed_form_segments == 0);
    CHECK(both.ode.stats.reinits == 2);
    // The shear segment is integrated identically; the rest start state is far off the manifold.
    const PopulationState& start = both.closed.samples[1].state;
    CHECK(start.x_f == both.ode.samples[1].state.x_f);
    CHECK(std::fabs(start.x_f - rest_state(r, t_rest).x_f) > 1e-3);
    double worst = 0.0;
    for (std::size_t i = 0; i < both.closed.samples.size(); ++i)
      worst = std::max(worst, max_diff(both.closed.samples[i].state, both.ode.samples[i].state));
    INFO("series " << c.series << ", " << c.rate << " 1/s, refloc " << c.refloc << ": worst " << worst);
    CHECK(worst <= 1e-10);
    // The check's bound of the smoothed switches is at rounding level for these states.
    CHECK(rest_segment_validity(r, c.draw, start, 600.0).deviation_bound <= 1e-15);
  }
}

TEST_CASE("closed-form rest from mixing: within the bound of the ODE's smoothed floc switch, healed later") {
  // From x_f0 = 0 the ODE (ε_f = 1e-6) draws hydration from x_d until x_f passes x* with
  // x* = exp(−x*/ε_f); the bound is β (x* + ε_f)/(aN x_d0² − β) (rest_segment.hpp).
  const Rates r = series_rates(1);
  const double eps = 1e-6;
  double lo = eps, hi = 40.0 * eps;  // bisection for x* (independent of the library's iteration)
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid < std::exp(-mid / eps) ? lo : hi) = mid;
  }
  CHECK(hi / eps == Approx(11.3834).epsilon(1e-4));
  const double bound = r.beta_per_s * (hi + eps) / (r.aN_per_s - r.beta_per_s);
  const PopulationState mix = initial_population_state(r, 0.0);
  const RestSegmentValidity v = rest_segment_validity(r, HydrationDraw::flocculated, mix, 300.0);
  CHECK(v.valid());
  CHECK(v.deviation_bound >= bound);
  CHECK(v.deviation_bound <= 1.01 * bound);
  CHECK(bound == Approx(1.06e-10).epsilon(0.01));

  Schedule s;
  s.segments.push_back(constant_segment(300.0, 0.0, "rest"));
  PopulationOptions o;
  o.rtol = 1e-13;
  o.atol = 1e-18;
  const std::vector<double> outputs{1e-6, 1e-3, 1.0, 10.0};
  const Pair both = run_both(r, o, s, outputs);
  REQUIRE(both.closed.samples.size() == 6);
  for (std::size_t i = 1; i < both.closed.samples.size(); ++i) {
    const double d = max_diff(both.closed.samples[i].state, both.ode.samples[i].state);
    INFO("t = " << both.closed.samples[i].state.t_s << " s: |closed form - ODE| = " << d);
    CHECK(d <= v.deviation_bound + 1e-12);                            // CVODE's own error ~1e-12
    if (both.closed.samples[i].state.t_s == 1e-3) CHECK(d > v.deviation_bound / 3.0);  // it is real
    if (both.closed.samples[i].state.t_s >= 10.0) CHECK(d <= 1e-12);  // decays as 1/(1 + aN t)²
  }
}

TEST_CASE("saturation at 35 °C: the rest that saturates falls back to CVODE (S3, 100 + 20 + 60 min)") {
  KineticParameters p = paper_series(3);
  p.T_C = 35.0;
  const Rates r = derive_rates(p);
  const double t_sat = 1.0 / r.beta_per_s;  // Eq 1 reaches N at t_i / f(T)
  CHECK(t_sat / 60.0 == Approx(163.2).margin(0.1));
  Schedule s;
  s.segments = {constant_segment(100.0 * 60.0, 0.0, "rest"), constant_segment(20.0 * 60.0, 10.0, "shear"),
                constant_segment(60.0 * 60.0, 0.0, "rest")};
  const std::vector<double> outputs{110.0 * 60.0, 150.0 * 60.0, 163.0 * 60.0, 170.0 * 60.0};
  for (const HydrationDraw draw : {HydrationDraw::flocculated, HydrationDraw::proportional}) {
    PopulationOptions o;
    o.hydration_draw = draw;
    o.rtol = 1e-10;
    o.atol = 1e-16;
    const Pair both = run_both(r, o, s, outputs);
    INFO("draw " << (draw == HydrationDraw::flocculated ? "flocculated" : "proportional"));
    CHECK(both.closed.stats.closed_form_segments == 1);   // the first rest (0–100 min)
    CHECK(both.closed.stats.closed_form_fallbacks == 1);  // the last rest saturates at 163 min
    CHECK(both.closed.stats.reinits == 2);
    REQUIRE(both.closed.samples.size() == both.ode.samples.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < both.closed.samples.size(); ++i) {
      REQUIRE(state_is_physical(both.closed.samples[i].state));
      worst = std::max(worst, max_diff(both.closed.samples[i].state, both.ode.samples[i].state));
    }
    CHECK(worst <= 1e-8);  // two CVODE runs at rtol 1e-10 (BDF's global error is 10–100× rtol)
    CHECK(both.closed.final_state().x_h == Approx(1.0).margin(1e-9));
    // The check itself, from the state at 120 min: 60 min saturates, 40 min (to 160 min) does not.
    const PopulationState at120 = both.closed.samples[3].state;
    REQUIRE(at120.t_s == 120.0 * 60.0);
    CHECK(rest_segment_validity(r, draw, at120, 3600.0).check == RestSegmentCheck::hydration_saturates);
    CHECK(rest_segment_validity(r, draw, at120, 2400.0).valid());
    CHECK(rest_segment_validity(r, draw, at120, t_sat - at120.t_s + 1.0).check ==
          RestSegmentCheck::hydration_saturates);
  }
}

TEST_CASE("flocs exhausted (κ×1000, no reflocculation): the rest falls back to CVODE; bad states rejected") {
  KineticParameters p = paper_series(1);
  p.kappa *= 1000.0;
  const Rates r = derive_rates(p);
  Schedule s;
  s.t_start_s = 600.0;
  s.segments = {constant_segment(60.0, 1000.0, "shear"), constant_segment(60.0, 0.0, "rest")};
  PopulationOptions o;
  o.reflocculate = false;  // shear empties the flocs into the inert pool: x_f ≈ 7e-9
  const PopulationResult res = PopulationIntegrator(r, o).run(s);
  CHECK(res.stats.closed_form_segments == 0);
  CHECK(res.stats.closed_form_fallbacks == 1);
  CHECK(res.stats.reinits == 2);
  const PopulationState after_shear = res.samples[1].state;
  CHECK(after_shear.x_f < 1e-7);
  CHECK(rest_segment_validity(r, HydrationDraw::flocculated, after_shear, 60.0).check ==
        RestSegmentCheck::flocs_exhausted);
  // The proportional draw has no floc switch: valid there.
  CHECK(rest_segment_validity(r, HydrationDraw::proportional, after_shear, 60.0).valid());
  for (const auto& smp : res.samples) REQUIRE(state_is_physical(smp.state));
  // Negative input and negative durations.
  PopulationState bad = after_shear;
  bad.x_f = -1e-12;
  CHECK(rest_segment_validity(r, HydrationDraw::flocculated, bad, 1.0).check == RestSegmentCheck::negative_state);
  CHECK_THROWS_AS(rest_segment_validity(r, HydrationDraw::flocculated, after_shear, -1.0), std::invalid_argument);
  CHECK_THROWS_AS(rest_segment_state(r, HydrationDraw::flocculated, after_shear, -1.0), std::invalid_argument);
  CHECK(std::string(rest_segment_check_name(RestSegmentCheck::flocs_exhausted)) == "flocs exhausted");
}

TEST_CASE("closed_form_rests switch: default on, no CVODE steps for a rest, outputs inside it exact") {
  const Rates r = series_rates(2);
  CHECK(PopulationOptions{}.closed_form_rests);
  Schedule s;
  s.t_start_s = 0.0;
  s.segments.push_back(constant_segment(1800.0, 0.0, "rest"));
  const std::vector<double> outputs{0.01, 1.0, 600.0};
  PopulationIntegrator ode(r, PopulationOptions{});
  const PopulationResult res = ode.run(s, outputs);
  CHECK(res.stats.steps == 0);
  CHECK(res.stats.rhs_evals == 0);
  CHECK(res.stats.reinits == 0);
  CHECK(res.stats.closed_form_segments == 1);
  REQUIRE(res.samples.size() == 5);
  for (std::size_t i = 1; i < res.samples.size(); ++i) {
    const RestState e = rest_state(r, res.samples[i].state.t_s);
    CHECK(std::fabs(res.samples[i].state.x_d - e.x_d) <= 2e-16);
    CHECK(std::fabs(res.samples[i].state.x_f - e.x_f) <= 2e-16);
    CHECK(res.samples[i].segment == 0);
  }
  PopulationOptions off;
  off.closed_form_rests = false;
  ode.set_options(off);
  const PopulationResult num = ode.run(s, outputs);
  CHECK(num.stats.steps > 100);
  CHECK(num.stats.closed_form_segments == 0);
  CHECK(num.stats.reinits == 1);
}
