// GSL cross-checks: QAG quadrature of Eq 11 vs exact Eq 12 (P3), gsl_odeiv2 vs CVODE on the
// same population ODE, and CVODE on Eq 11 itself.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "helpers.hpp"
#include "kinetics/eq11_ode.hpp"
#include "kinetics/gsl_crosscheck.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"
#include "kinetics/work_precision.hpp"

using namespace thixodem::kinetics;

TEST_CASE("P3 exact Eq 12 against GSL quadrature of Eq 11: max |delta| <= 1e-12 on the audit grid") {
  double worst = 0.0;
  for (int series = 1; series <= 3; ++series) {
    const Rates r = series_rates(series);
    for (const double t0_min : {0.0, 5.0, 10.0, 20.0, 30.0})
      for (const double ts : {0.0, 1.0, 10.0, 60.0, 120.0, 300.0, 600.0})
        for (const double g : {1.0, 10.0}) {
          const QuadratureResult q = eq11_quadrature(r, t0_min * 60.0, ts, g);
          worst = std::max(worst, std::fabs(q.x_fa_raw - eq12_exact(r, t0_min * 60.0, ts, g).x_fa_raw));
        }
  }
  CHECK(worst <= 1e-12);
}

TEST_CASE("P3 exact Eq 12 against CVODE integrating Eq 11 (rtol 1e-13): max |delta| <= 1e-10") {
  const std::vector<double> ts{0.0, 1.0, 10.0, 60.0, 120.0, 300.0, 600.0};
  double worst = 0.0;
  for (int series = 1; series <= 3; ++series) {
    const Rates r = series_rates(series);
    for (const double t0_min : {0.0, 10.0, 30.0})
      for (const double g : {1.0, 10.0}) {
        const Eq11OdeResult o = eq11_cvode(r, t0_min * 60.0, g, ts);
        REQUIRE(o.x_fa_raw.size() == ts.size());
        for (std::size_t k = 0; k < ts.size(); ++k)
          worst = std::max(worst, std::fabs(o.x_fa_raw[k] - eq12_exact(r, t0_min * 60.0, ts[k], g).x_fa_raw));
      }
  }
  CHECK(worst <= 1e-10);
}

TEST_CASE("gsl_odeiv2 msbdf (analytic Jacobian), rk8pd and rkf45 agree with CVODE on the viscometer schedule") {
  const Rates r = series_rates(1);
  const Schedule s = default_work_precision_schedule();
  PopulationOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-16;
  for (const bool closed_form_rests : {false, true}) {  // GSL always integrates the rest
  o.closed_form_rests = closed_form_rests;
  const PopulationResult cv = PopulationIntegrator(r, o).run(s);
  for (const GslMethod m : {GslMethod::msbdf, GslMethod::rk8pd, GslMethod::rkf45}) {
    const PopulationResult g = integrate_population_gsl(r, s, o, m);
    REQUIRE(g.samples.size() == cv.samples.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < g.samples.size(); ++i) {
      worst = std::max({worst, std::fabs(g.samples[i].state.x_f - cv.samples[i].state.x_f),
                        std::fabs(g.samples[i].state.x_d - cv.samples[i].state.x_d),
                        std::fabs(g.samples[i].state.x_h - cv.samples[i].state.x_h)});
      REQUIRE(state_is_physical(g.samples[i].state));
    }
    INFO(gsl_method_name(m));
    CHECK(worst <= 1e-9);
    CHECK(g.stats.steps > 0);
    CHECK(g.stats.rhs_evals > 0);
    if (m == GslMethod::msbdf) CHECK(g.stats.jac_evals > 0);
    else CHECK(g.stats.jac_evals == 0);
    CHECK(g.stats.closed_form_segments == 0);
    CHECK(g.stats.reinits == 10);
  }
  }
}

TEST_CASE("GSL integrators reproduce the rest closed forms and the no-reflocculation variant") {
  const Rates r = series_rates(3);
  Schedule rest;
  rest.segments.push_back(constant_segment(1800.0, 0.0));
  PopulationOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-16;
  const std::vector<double> outputs{1.0, 600.0};
  for (const GslMethod m : {GslMethod::msbdf, GslMethod::rk8pd}) {
    const PopulationResult g = integrate_population_gsl(r, rest, o, m, outputs);
    for (std::size_t i = 1; i < g.samples.size(); ++i) {
      const RestState e = rest_state(r, g.samples[i].state.t_s);
      CHECK(rel_diff(g.samples[i].state.x_f, e.x_f) <= 1e-8);
      CHECK(rel_diff(g.samples[i].state.x_d, e.x_d) <= 1e-6);
    }
  }
  Schedule shear;
  shear.t_start_s = 600.0;
  shear.segments.push_back(constant_segment(300.0, 10.0));
  o.reflocculate = false;
  const PopulationState a = integrate_population_gsl(series_rates(1), shear, o, GslMethod::msbdf).final_state();
  const PopulationState b = PopulationIntegrator(series_rates(1), o).final_state(shear);
  CHECK(a.x_f == Approx(b.x_f).margin(1e-9));
  CHECK(a.x_d_inert == Approx(b.x_d_inert).margin(1e-9));
}

TEST_CASE("quadrature at t* = 0 returns the rest state and bad arguments are rejected") {
  const Rates r = series_rates(1);
  CHECK(eq11_quadrature(r, 600.0, 0.0, 10.0).x_fa_raw == x_f_eq4(r, 600.0));
  CHECK_THROWS_AS(eq11_quadrature(r, -1.0, 1.0, 1.0), std::invalid_argument);
  const std::vector<double> descending{10.0, 1.0};
  CHECK_THROWS_AS(eq11_cvode(r, 0.0, 1.0, descending), std::invalid_argument);
}
