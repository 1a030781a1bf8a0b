// Hard cases of the kinetics (audit D): stiff start, t0 = 0 exactly, t0 = 1e-9 s, hydration
// saturation at 35 °C and 5 °C, shear up to 1e3 1/s, κ ×1000, 100 segments, ramps.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "helpers.hpp"
#include "kinetics/gsl_crosscheck.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"

using namespace thixodem::kinetics;

namespace {
void require_physical(const PopulationResult& res, double sum_tol = 1e-12) {
  for (const auto& smp : res.samples) {
    INFO("t = " << smp.state.t_s << " x_h=" << smp.state.x_h << " x_d=" << smp.state.x_d
                << " x_f=" << smp.state.x_f);
    REQUIRE(state_is_physical(smp.state, sum_tol));
  }
}
}  // namespace

TEST_CASE("stiff start: Brownian time 0.19 s against hours of hydration, from mixing, CVODE vs Eq 3") {
  const Rates r = series_rates(1);
  CHECK(2.0 * r.aN_per_s / r.beta_per_s == Approx(2.3e5).epsilon(0.02));  // stiffness ratio (A4)
  Schedule s;
  s.segments.push_back(constant_segment(4.0 * 3600.0, 0.0, "rest 4 h"));
  PopulationOptions o;
  o.rtol = 1e-9;
  o.closed_form_rests = false;  // CVODE through the stiff start
  const std::vector<double> outputs{0.05, 0.185, 0.5, 2.0, 3600.0};
  const PopulationResult res = integrate_population(paper_series(1), s, o, outputs);
  require_physical(res);
  for (const auto& smp : res.samples) {
    const RestState e = rest_state(r, smp.state.t_s);
    CHECK(std::fabs(smp.state.x_d - e.x_d) <= 1e-8);
    CHECK(std::fabs(smp.state.x_f - e.x_f) <= 1e-8);
  }
  CHECK(res.stats.steps < 5000);  // an implicit method does not need Δt < τ_B for hours
  // By default the rest is the closed form: no steps at all.
  const PopulationResult cf = integrate_population(paper_series(1), s, PopulationOptions{}, outputs);
  CHECK(cf.stats.steps == 0);
  CHECK(cf.stats.closed_form_segments == 1);
}

TEST_CASE("t0 = 0 exactly: closed forms and ODE start from mixing (x_d = 1) without NaN") {
  const Rates r = series_rates(1);
  const RestState s0 = rest_state(r, 0.0);
  CHECK((s0.x_d == 1.0 && s0.x_f == 0.0 && s0.x_h == 0.0));
  for (const double g : {1.0, 10.0, 1000.0}) {
    const ShearClosedForm ex = eq12_exact(r, 0.0, 10.0, g);
    const ShearClosedForm pr = eq12_printed(r, 0.0, 10.0, g);
    CHECK(std::isfinite(ex.x_fa_raw));
    CHECK(std::isfinite(pr.x_fa_raw));
    CHECK(ex.x_fa == 0.0);  // negative raw value, clamped (audit A3)
    CHECK(ex.clamped);
  }
  // Shear right after mixing: Brownian flocculation wins within ~1 s even under shear (B4: ≈0.98).
  Schedule s;
  s.segments.push_back(constant_segment(300.0, 2.094));
  const PopulationResult res = integrate_population(paper_series(1), s);
  require_physical(res);
  CHECK(res.final_state().x_f == Approx(0.98123).margin(2e-5));
}

TEST_CASE("t0 = 1e-9 s: the closed-form start keeps its digits and the ODE matches Eqs 1/3/4 later") {
  const Rates r = series_rates(1);
  Schedule s;
  s.t_start_s = 1e-9;
  s.segments.push_back(constant_segment(600.0 - 1e-9, 0.0, "rest"));
  PopulationOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-17;
  o.closed_form_rests = false;  // the ODE from the closed-form start, integrated by CVODE
  const std::vector<double> outputs{1e-6, 1.0, 60.0};
  const PopulationResult res = integrate_population(paper_series(1), s, o, outputs);
  require_physical(res);
  // Start: z/(1+z) − βt with z = aN·1e-9, in long double.
  const long double z = static_cast<long double>(r.aN_per_s) * 1e-9L;
  const long double x_f_ref = z / (1.0L + z) - static_cast<long double>(r.beta_per_s) * 1e-9L;
  const PopulationState& start = res.samples.front().state;
  CHECK(rel_diff(start.x_f, static_cast<double>(x_f_ref)) <= 1e-14);
  for (std::size_t i = 1; i < res.samples.size(); ++i) {
    const RestState e = rest_state(r, res.samples[i].state.t_s);
    // x_f is tiny at 1 µs (5e-6): its error is set by the tolerance on x_d ≈ 1.
    CHECK(std::fabs(res.samples[i].state.x_f - e.x_f) <= 1e-10);
    CHECK(rel_diff(res.samples[i].state.x_d, e.x_d) <= 1e-6);
    if (res.samples[i].state.t_s >= 1.0) CHECK(rel_diff(res.samples[i].state.x_f, e.x_f) <= 1e-9);
  }
}

TEST_CASE("hydration saturation at 35 °C: the saturating ODE reaches x_h = 1 and stays there (S3, 180 min)") {
  KineticParameters p = paper_series(3);
  p.T_C = 35.0;
  Schedule s;
  s.segments.push_back(constant_segment(100.0 * 60.0, 0.0, "rest"));
  s.segments.push_back(constant_segment(20.0 * 60.0, 10.0, "shear"));
  s.segments.push_back(constant_segment(60.0 * 60.0, 0.0, "rest"));
  for (const HydrationDraw draw : {HydrationDraw::flocculated, HydrationDraw::proportional})
    for (const bool refloc : {true, false})
    for (const bool closed_form_rests : {true, false}) {
      PopulationOptions o;
      o.hydration_draw = draw;
      o.reflocculate = refloc;
      o.closed_form_rests = closed_form_rests;
      const std::vector<double> outputs{150.0 * 60.0, 163.0 * 60.0, 170.0 * 60.0};
      const PopulationResult res = integrate_population(p, s, o, outputs);
      require_physical(res);
      const PopulationState f = res.final_state();
      CHECK(f.x_h == Approx(1.0).margin(1e-9));
      CHECK(f.x_f <= 1e-9);
      CHECK(f.x_d <= 1e-9);
      // Rounding-level overshoots of the saturated corner x_f = x_d = 0 (≈ 100 atol at most:
      // 1.2e-12 with CVODE only and the flocculated draw, at the end of the saturated rest).
      CHECK(res.stats.max_negative_clamped <= 2e-12);
      // The last rest saturates inside (163 min): it always falls back to CVODE.
      CHECK(res.stats.closed_form_fallbacks == (closed_form_rests ? 1 : 0));
    }
  // Closed form: clamped at saturation (audit D2).
  const RestState e = rest_state(derive_rates(p), 180.0 * 60.0);
  CHECK(e.clamp == RestClamp::hydration_saturated);
}

TEST_CASE("hydration at 5 °C: slower by f(5 °C) = 0.3693, saturation after 975 min (S1, 17 h rest)") {
  KineticParameters p = paper_series(1);
  p.T_C = 5.0;
  const Rates r = derive_rates(p);
  Schedule s;
  s.segments.push_back(constant_segment(17.0 * 3600.0, 0.0, "rest 17 h"));
  const std::vector<double> outputs{600.0, 900.0 * 60.0};
  const PopulationResult res = integrate_population(p, s, PopulationOptions{}, outputs);
  require_physical(res);
  CHECK(res.samples[1].state.x_h == Approx(r.beta_per_s * 600.0).epsilon(1e-8));
  CHECK(res.samples[1].state.x_h == Approx(0.3693 * 600.0 / (360.0 * 60.0)).epsilon(1e-3));
  CHECK(res.samples[2].state.x_f == Approx(rest_state(r, 900.0 * 60.0).x_f).epsilon(1e-6));
  CHECK(res.final_state().x_h == Approx(1.0).margin(1e-9));
  CHECK(res.stats.closed_form_fallbacks == 1);  // saturates inside the 17 h rest: CVODE
  // kT with T in kelvin changes τ_B by only a few % (audit D6: 0.195 s at 5 °C).
  CHECK(r.tau_B_s() == Approx(0.195).margin(5e-4));
}

TEST_CASE("shear rates up to 1e3 1/s: quasi-steady x_d* = sqrt(c x_f / aN), no NaN, conservation") {
  const Rates r = series_rates(1);
  for (const double g : {100.0, 1000.0}) {
    Schedule s;
    s.t_start_s = 600.0;
    s.segments.push_back(constant_segment(120.0, g));
    const PopulationResult res = integrate_population(paper_series(1), s);
    require_physical(res);
    const PopulationState f = res.final_state();
    const double c = r.c_per_s(g);
    // Steady balance aN x_d² = c x_f − (hydration draws from flocs: h_d ≈ 0): x_d* (audit D5: 3–11 %).
    CHECK(r.aN_per_s * f.x_d * f.x_d == Approx(c * f.x_f).epsilon(2e-3));
    CHECK(f.x_d > 0.03);
    CHECK(f.x_d < 0.12);
  }
}

TEST_CASE("kappa a thousand times larger (0.0625) at 1e3 1/s: stiff shear c = 62.5 1/s, both variants") {
  KineticParameters p = paper_series(1);
  p.kappa *= 1000.0;
  const Rates r = derive_rates(p);
  CHECK(r.c_per_s(1000.0) == Approx(62.5));
  Schedule s;
  s.t_start_s = 600.0;
  s.segments.push_back(constant_segment(60.0, 1000.0));
  s.segments.push_back(constant_segment(60.0, 0.0, "rest"));
  for (const bool refloc : {true, false}) {
    PopulationOptions o;
    o.reflocculate = refloc;
    const std::vector<double> outputs{601.0, 630.0};
    const PopulationResult res = integrate_population(p, s, o, outputs);
    require_physical(res);
    const PopulationState mid = res.samples[2].state;  // t = 630 s, under shear
    if (refloc) {
      // Fast equilibrium: aN x_d² = c x_f.
      CHECK(r.aN_per_s * mid.x_d * mid.x_d == Approx(r.c_per_s(1000.0) * mid.x_f).epsilon(1e-3));
    } else {
      CHECK(mid.x_f < 1e-6);                       // Eq 10: e^{−62.5 t}
      CHECK(mid.x_d_inert > 0.95);
    }
    // After shear stops, reflocculation recovers the flocs within seconds; the inert pool cannot.
    const PopulationState end = res.final_state();
    if (refloc) CHECK(end.x_f > 0.95);
    else CHECK(end.x_f < 0.01);
    // The rest: closed form from x_d = 0.90 with reflocculation; flocs exhausted without (CVODE).
    CHECK(res.stats.closed_form_segments == (refloc ? 1 : 0));
    CHECK(res.stats.closed_form_fallbacks == (refloc ? 0 : 1));
  }
  // Eq 12 is useless here (negative after 1/c = 16 ms): clamped to 0.
  CHECK(eq12_exact(r, 600.0, 1.0, 1000.0).x_fa == 0.0);
}

TEST_CASE("100-segment rest/shear schedule: physical at every sample, CVODE agrees with GSL rk8pd") {
  const Rates r = series_rates(1);
  Schedule s;
  s.t_start_s = 0.0;
  const double rates[] = {0.0, 1.0, 0.0, 10.0, 0.0, 100.0, 0.0, 1000.0, 2.094, 0.5};
  for (int k = 0; k < 100; ++k) s.segments.push_back(constant_segment(10.0 + (k % 7), rates[k % 10]));
  PopulationOptions o;
  o.rtol = 1e-9;
  PopulationIntegrator ode(r, o);
  const PopulationResult a = ode.run(s);
  REQUIRE(a.samples.size() == 101);
  require_physical(a);
  CHECK(a.stats.reinits == 60);               // the 60 shear segments: CVODE
  CHECK(a.stats.closed_form_segments == 40);  // the 40 rests: closed form
  CHECK(a.stats.closed_form_fallbacks == 0);
  PopulationOptions tight;
  tight.rtol = 1e-11;
  tight.atol = 1e-16;
  const PopulationResult b = integrate_population_gsl(r, s, tight, GslMethod::rk8pd);
  REQUIRE(b.samples.size() == a.samples.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.samples.size(); ++i)
    worst = std::max({worst, std::fabs(a.samples[i].state.x_f - b.samples[i].state.x_f),
                      std::fabs(a.samples[i].state.x_d - b.samples[i].state.x_d)});
  CHECK(worst <= 1e-7);
}

TEST_CASE("time-dependent shear (ramp and function) against the exact decay with aN = beta = 0") {
  // With no Brownian motion and no hydration the ODE is dx_f/dt = −c(t) x_f: x_f = x_f0 e^{−∫c}.
  Rates r = series_rates(1);
  r.aN_per_s = 0.0;
  r.beta_per_s = 0.0;
  r.x_d0 = 0.4;  // x_f(0) = 0.6 at mixing
  Schedule s;
  Segment ramp;
  ramp.duration_s = 100.0;
  ramp.shear_rate_start_per_s = 0.0;
  ramp.shear_rate_end_per_s = 200.0;
  Segment func;
  func.duration_s = 50.0;
  func.shear_rate_of_time = [](double t) { return 50.0 * (1.0 + std::sin(0.2 * t)); };
  s.segments = {ramp, func};
  PopulationOptions o;
  o.rtol = 1e-11;  // BDF's global error is 10–100× rtol
  o.atol = 1e-16;
  for (const bool refloc : {true, false}) {
    o.reflocculate = refloc;
    PopulationIntegrator ode(r, o);
    const PopulationResult res = ode.run(s);
    const double k = r.kappa_over_cos;
    const double int_ramp = k * 0.5 * 200.0 * 100.0;
    const double int_func = k * 50.0 * (50.0 + (1.0 - std::cos(0.2 * 50.0)) / 0.2);
    CHECK(res.samples[1].state.x_f == Approx(0.6 * std::exp(-int_ramp)).epsilon(1e-8));
    CHECK(res.samples[2].state.x_f == Approx(0.6 * std::exp(-int_ramp - int_func)).epsilon(1e-8));
    CHECK(res.samples[2].state.x_d == Approx(1.0 - res.samples[2].state.x_f).epsilon(1e-12));
  }
}

TEST_CASE("hydration + shear without Brownian motion: x_f = (x_f0 + beta/c) e^{-ct} - beta/c") {
  Rates r = series_rates(1);
  r.aN_per_s = 0.0;
  r.x_d0 = 0.1;
  Schedule s;
  s.segments.push_back(constant_segment(600.0, 10.0));
  PopulationOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-16;
  const PopulationState f = PopulationIntegrator(r, o).final_state(s);
  const double c = r.c_per_s(10.0), b = r.beta_per_s;
  CHECK(f.x_f == Approx((0.9 + b / c) * std::exp(-c * 600.0) - b / c).epsilon(1e-9));
  CHECK(f.x_h == Approx(b * 600.0).epsilon(1e-10));
}
