// The closed-form constant-shear segment (kinetics/shear_segment.hpp): the Riccati/Airy solution
// against CVODE and against the limits it must reproduce, its validity check, and its (opt-in)
// use by PopulationIntegrator (PopulationOptions::closed_form_shear).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "kinetics/gsl_crosscheck.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_segment.hpp"
#include "kinetics/work_precision.hpp"

using namespace thixodem::kinetics;

namespace {

double max_diff(const PopulationState& a, const PopulationState& b) {
  return std::max({std::fabs(a.x_h - b.x_h), std::fabs(a.x_d - b.x_d), std::fabs(a.x_f - b.x_f),
                   std::fabs(a.x_d_inert - b.x_d_inert)});
}

}  // namespace

TEST_CASE("closed-form shear segment equals CVODE (rtol 1e-13) on the viscometer levels, 1e3 1/s and κ×1000") {
  struct Case { int series; double T_C, t0_s, duration_s, rate, kappa_scale, tol; };
  const Case cases[] = {
      {1, 20.0, 300.0, 30.0, 2.0 * 2.0 * std::numbers::pi * 0.5 / 60.0, 1.0, 1e-12},  // 0.5 rpm
      {1, 20.0, 300.0, 30.0, 2.0 * 2.0 * std::numbers::pi * 10.0 / 60.0, 1.0, 1e-12}, // 10 rpm
      {2, 20.0, 600.0, 300.0, 10.0, 1.0, 1e-12},                          // P8-like
      {3, 35.0, 1800.0, 600.0, 100.0, 1.0, 1e-12},
      {1, 5.0, 600.0, 120.0, 1000.0, 1.0, 2e-12},
      // c = 62.5 1/s: x_d from 3e-4 to 0.9 within 0.1 s, the hardest transient for CVODE.
      {1, 20.0, 600.0, 60.0, 1000.0, 1000.0, 5e-12},
  };
  for (const Case& c : cases) {
    KineticParameters p = paper_series(c.series);
    p.T_C = c.T_C;
    p.kappa *= c.kappa_scale;
    const Rates r = derive_rates(p);
    Schedule s;
    s.t_start_s = c.t0_s;
    s.segments.push_back(constant_segment(c.duration_s, c.rate, "shear"));
    std::vector<double> outputs;
    for (const double f : {1e-6, 1e-3, 0.01, 0.1, 0.5}) outputs.push_back(c.t0_s + f * c.duration_s);
    PopulationOptions o;
    o.rtol = 1e-13;
    o.atol = 1e-18;
    const PopulationResult ode = PopulationIntegrator(r, o).run(s, outputs);
    o.closed_form_shear = true;
    const PopulationResult cf = PopulationIntegrator(r, o).run(s, outputs);
    CHECK(cf.stats.closed_form_segments == 1);
    CHECK(cf.stats.steps == 0);
    REQUIRE(cf.samples.size() == ode.samples.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < cf.samples.size(); ++i) {
      REQUIRE(state_is_physical(cf.samples[i].state));
      worst = std::max(worst, max_diff(cf.samples[i].state, ode.samples[i].state));
    }
    INFO("series " << c.series << ", T " << c.T_C << " C, " << c.rate << " 1/s, kappa x" << c.kappa_scale
                   << ": worst " << worst);
    CHECK(worst <= c.tol);
    const PopulationState s0 = initial_population_state(r, c.t0_s);
    CHECK(shear_segment_validity(r, PopulationOptions{}, s0, c.rate, c.duration_s).deviation_bound <= 1e-15);
  }
}

TEST_CASE("closed-form shear segment: the quasi-steady state, hydration-free limit and composition") {
  const Rates r = series_rates(1);
  // Long shear: x_d → the quasi-steady root of aN x_d² + c x_d = c S (audit D5, S = x_d + x_f).
  const double rate = 100.0, c = r.c_per_s(rate);
  const PopulationState s0 = initial_population_state(r, 600.0);
  const PopulationState e = shear_segment_state(r, s0, rate, 600.0);
  const double S = e.x_d + e.x_f;
  const double x_qs = (-c + std::sqrt(c * c + 4.0 * r.aN_per_s * c * S)) / (2.0 * r.aN_per_s);
  // The slow drift of S (rate β) keeps x_d a relative ~β/(2√q) ≈ 1e-3 behind the frozen root.
  CHECK(e.x_d == Approx(x_qs).epsilon(3e-3));
  CHECK(e.x_h == Approx(s0.x_h + r.beta_per_s * 600.0).epsilon(1e-15));
  CHECK(e.x_h + e.x_d + e.x_f == Approx(1.0).margin(4e-16));
  // Composition: an exact solution of an autonomous ODE; τ1 then τ2 equals τ1 + τ2.
  const PopulationState a = shear_segment_state(r, shear_segment_state(r, s0, rate, 7.5), rate, 120.0);
  const PopulationState b = shear_segment_state(r, s0, rate, 127.5);
  CHECK(max_diff(a, b) <= 1e-14);
  // At τ = 0 it is the start state.
  CHECK(max_diff(shear_segment_state(r, s0, rate, 0.0), s0) <= 1e-16);
  // β → 0: the Riccati equation with constant coefficients, x_d(t) by tanh (closed form).
  Rates slow = r;
  slow.beta_per_s = 1e-14;
  const double q = 0.25 * c * c + slow.aN_per_s * c * (s0.x_d + s0.x_f), sq = std::sqrt(q);
  const double p0 = slow.aN_per_s * s0.x_d + 0.5 * c;
  for (const double t : {0.1, 1.0, 10.0}) {
    const double th = std::tanh(sq * t);
    const double p = sq * (p0 + sq * th) / (sq + p0 * th);
    const double x_d = (p - 0.5 * c) / slow.aN_per_s;
    CHECK(shear_segment_state(slow, s0, rate, t).x_d == Approx(x_d).epsilon(1e-12));
  }
}

TEST_CASE("closed-form shear segment validity: what it does not cover falls back to CVODE") {
  const Rates r = series_rates(1);
  const PopulationState s0 = initial_population_state(r, 600.0);
  PopulationOptions o;
  CHECK(shear_segment_validity(r, o, s0, 10.0, 300.0).valid());
  o.reflocculate = false;
  CHECK(shear_segment_validity(r, o, s0, 10.0, 300.0).check == ShearSegmentCheck::not_applicable);
  o.reflocculate = true;
  o.hydration_draw = HydrationDraw::proportional;
  CHECK(shear_segment_validity(r, o, s0, 10.0, 300.0).check == ShearSegmentCheck::not_applicable);
  o.hydration_draw = HydrationDraw::flocculated;
  CHECK(shear_segment_validity(r, o, s0, 0.0, 300.0).check == ShearSegmentCheck::not_applicable);
  // Right after mixing the flocs are still 0: the smoothed draw matters there.
  CHECK(shear_segment_validity(r, o, initial_population_state(r, 0.0), 2.094, 300.0).check ==
        ShearSegmentCheck::flocs_exhausted);
  // Saturation inside the segment (S1, t_i = 360 min at 20 °C).
  CHECK(shear_segment_validity(r, o, initial_population_state(r, 350.0 * 60.0), 10.0, 1200.0).check ==
        ShearSegmentCheck::hydration_saturates);
  // c ≫ aN: x_d = (p − c/2)/aN would lose its digits.
  KineticParameters p = paper_series(1);
  p.kappa *= 1e5;
  const Rates big = derive_rates(p);
  CHECK(shear_segment_validity(big, o, initial_population_state(big, 600.0), 1000.0, 1.0).check ==
        ShearSegmentCheck::ill_conditioned);
  PopulationState bad = s0;
  bad.x_d = -1e-12;
  CHECK(shear_segment_validity(r, o, bad, 10.0, 1.0).check == ShearSegmentCheck::negative_state);
  CHECK_THROWS_AS(shear_segment_state(r, s0, 0.0, 1.0), std::invalid_argument);
  CHECK_THROWS_AS(shear_segment_state(r, s0, 10.0, -1.0), std::invalid_argument);
  CHECK(std::string(shear_segment_check_name(ShearSegmentCheck::ill_conditioned)) == "ill conditioned");

  // In the integrator: ramps, functions of time, no reflocculation and the mixing start go to
  // CVODE; only the cases of the closed form's own kind that fail its check count as fallbacks.
  Schedule s;
  s.t_start_s = 0.0;
  Segment ramp = constant_segment(30.0, 1.0, "ramp");
  ramp.shear_rate_end_per_s = 5.0;
  s.segments = {constant_segment(60.0, 2.0, "shear from mixing"), ramp, constant_segment(30.0, 5.0, "shear")};
  PopulationOptions on;
  on.closed_form_shear = true;
  const PopulationResult res = integrate_population(paper_series(1), s, on);
  CHECK(res.stats.closed_form_segments == 1);   // the last, constant level
  CHECK(res.stats.closed_form_fallbacks == 1);  // the shear from mixing (x_f0 = 0)
  CHECK(res.stats.reinits == 2);
  PopulationOptions off = on;
  off.closed_form_shear = false;
  off.rtol = 1e-12;
  off.atol = 1e-16;
  const PopulationResult ref = integrate_population(paper_series(1), s, off);
  CHECK(max_diff(res.final_state(), ref.final_state()) <= 1e-8);  // on's CVODE parts at rtol 1e-8
  CHECK_FALSE(PopulationOptions{}.closed_form_shear);            // opt-in
}

TEST_CASE("every segment of the viscometer schedule in closed form: agrees with GSL rk8pd (rtol 1e-12)") {
  const Rates r = series_rates(1);
  const Schedule s = default_work_precision_schedule();
  PopulationOptions o;
  o.closed_form_shear = true;
  const PopulationResult cf = PopulationIntegrator(r, o).run(s);
  CHECK(cf.stats.closed_form_segments == 10);
  CHECK(cf.stats.steps == 0);
  PopulationOptions tight;
  tight.rtol = 1e-12;
  tight.atol = 1e-18;
  const PopulationResult rk = integrate_population_gsl(r, s, tight, GslMethod::rk8pd);
  REQUIRE(rk.samples.size() == cf.samples.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < cf.samples.size(); ++i) worst = std::max(worst, max_diff(cf.samples[i].state, rk.samples[i].state));
  CHECK(worst <= 1e-12);
  // D7 values (audit): 0.98549 after the rest, 0.97483 after the 10 rpm level, 0.97181 at the end.
  CHECK(cf.samples[1].state.x_f == Approx(0.98549).margin(5e-6));
  CHECK(cf.samples[6].state.x_f == Approx(0.97483).margin(5e-6));
  CHECK(cf.samples[10].state.x_f == Approx(0.97181).margin(5e-6));
}
