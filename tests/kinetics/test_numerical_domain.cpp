// The numerical domain (kinetics/numerical_domain.hpp): its corners integrate soundly, inputs
// beyond it are refused with the key and the limit, and an integration that goes wrong anyway is
// a failure that says where and why — never a renormalised state or a raw solver message.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "helpers.hpp"
#include "kinetics/numerical_domain.hpp"
#include "kinetics/schedule_walk.hpp"

using namespace thixodem::kinetics;
namespace dom = thixodem::kinetics::domain;
using Catch::Matchers::Contains;

namespace {

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

Schedule one_segment(double t_start_s, double dt_s, double shear_rate_per_s) {
  Schedule s;
  s.t_start_s = t_start_s;
  s.segments.push_back(constant_segment(dt_s, shear_rate_per_s));
  return s;
}

}  // namespace

TEST_CASE("numerical domain: its corners integrate soundly through saturation") {
  // aN, β and c at the ends of their ranges, from mixing and from rest, both reflocculation
  // variants and draws, closed-form rests on and off, at the corners of the tolerance domain:
  // CVODE never fails and the projection removes rounding only. Measured worst: 7.4e-10 (a
  // negative clamped and the sum it restores; rtol 1e-7, atol 1e-14); checked at 1e-8.
  long runs = 0;
  double worst = 0.0;
  for (const auto& [rtol, atol] : {std::pair{dom::min_rtol, dom::min_atol},
                                   {dom::max_rtol, dom::max_atol}, {1e-8, dom::max_atol}})
    for (const double aN : {0.0, 5.4, dom::max_brownian_rate_per_s})
      for (const double beta : {1e-10, 4.6e-5, dom::max_hydration_rate_per_s})
        for (const double c : {0.0, dom::max_shear_c_per_s})
          for (const double t0 : {0.0, 600.0})
            for (const bool refloc : {true, false})
              for (const bool closed_form_rests : {true, false})
                for (const HydrationDraw draw : {HydrationDraw::flocculated, HydrationDraw::proportional}) {
                  Rates r;
                  r.aN_per_s = aN;
                  r.beta_per_s = beta;
                  r.kappa_over_cos = c / 1e3;  // c at the 1e3 1/s of the shear segments
                  r.x_d0 = 1.0;
                  const double long_shear = std::min(dom::max_time_after_mixing_s - t0 - 400.0, 1.5 / beta);
                  Schedule s;
                  s.t_start_s = t0;
                  s.segments = {constant_segment(100.0, 0.0), constant_segment(1e-3, 1e3),
                                constant_segment(60.0, 1e3), constant_segment(100.0, 0.0),
                                constant_segment(long_shear, 1e3), constant_segment(100.0, 0.0)};
                  PopulationOptions o;
                  o.rtol = rtol;
                  o.atol = atol;
                  o.reflocculate = refloc;
                  o.closed_form_rests = closed_form_rests;
                  o.hydration_draw = draw;
                  INFO("rtol " << rtol << " atol " << atol << " aN " << aN << " beta " << beta << " c "
                               << c << " t0 " << t0 << " refloc " << refloc << " closed-form rests "
                               << closed_form_rests << " proportional " << (draw == HydrationDraw::proportional));
                  PopulationIntegrator integrator(r, o);
                  const PopulationResult res = integrator.run(s);
                  ++runs;
                  for (const PopulationSample& smp : res.samples) CHECK(state_is_physical(smp.state));
                  const double m = std::max(res.stats.max_sum_correction, res.stats.max_negative_clamped);
                  CHECK(m <= 1e-8);
                  worst = std::max(worst, m);
                }
  CHECK(runs == 864);
  CHECK(worst > 0.0);
}

TEST_CASE("numerical domain: parameters whose rates leave it are refused, naming the key to change") {
  KineticParameters p = paper_series(1);
  // Each key's own range first: the examples kappa = 1e300, eta_Pa_s = 1e-300.
  p.kappa = 1e300;
  CHECK_THAT(parameter_problems(p).front(), Contains("kappa: must be in [0, 100]"));
  p = paper_series(1);
  p.eta_Pa_s = 1e-300;
  CHECK_THAT(parameter_problems(p).front(), Contains("eta_Pa_s: must be a viscosity in [1e-06, 1000] Pa·s"));
  CHECK_THROWS_AS(derive_rates(p), std::invalid_argument);
  // Valid one by one, not together: the Brownian rate aN = 8 kT N/(3 eta).
  p = paper_series(1);
  p.N = 1e24;
  const auto problems = parameter_problems(p);
  REQUIRE(problems.size() == 1);
  CHECK_THAT(problems.front(), Contains("eta_Pa_s: with N = 1e+24"));
  CHECK_THAT(problems.front(), Contains("above the verified 1000 1/s; raise eta_Pa_s or lower N"));
  // The hydration rate beta = f(T)/t_i.
  p = paper_series(1);
  p.t_i_min = 0.01;  // beta = 1.7 1/s
  CHECK_THAT(parameter_problems(p).front(), Contains("t_i_min: with t_i_min = 0.01"));
  CHECK_THAT(parameter_problems(p).front(), Contains("above the verified 1 1/s"));
  p = paper_series(1);
  p.E_J_per_mol = 1e6;
  CHECK_THAT(parameter_problems(p).front(), Contains("E_J_per_mol: must be an activation energy in (0, 200000]"));
  p = paper_series(1);
  p.dk_n_N_per_m = 1e300;
  CHECK_THAT(parameter_problems(p).front(), Contains("dk_n_N_per_m: must be a stiffness in [0, 1e+12] N/m"));
  // The paper's mortars are inside, at both readings.
  for (int series = 1; series <= 3; ++series)
    for (const UnitReading u : {UnitReading::si, UnitReading::paper_table}) {
      KineticParameters q = paper_series(series);
      q.units = u;
      CHECK(parameter_problems(q).empty());
    }
  // The integrator checks rates given directly too.
  Rates r = series_rates(1);
  r.aN_per_s = 1e4;
  CHECK_THAT(message_of([&] { PopulationIntegrator bad(r); }), Contains("rates aN_per_s: must be in [0, 1000] 1/s"));
  r = series_rates(1);
  r.beta_per_s = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(message_of([&] { PopulationIntegrator bad(r); }), Contains("rates beta_per_s"));
}

TEST_CASE("numerical domain: a shear rate of 1e60 1/s is refused, not integrated into x_h = 1") {
  // Once, 60 s at 1e60 1/s ended with every particle hydrated (x_h = 1, x_d = x_f = 0) and "0
  // negative clamps": CVODE's Newton matrix no longer conserved the sum (c = 6e55 1/s), and the
  // projection renormalised what was left. Infinite shear disperses flocs; it never hydrates
  // them — beyond c = 100 1/s the input is refused instead.
  const Rates r = series_rates(1);
  PopulationIntegrator integrator(r);
  const PopulationState rest = initial_population_state(r, 600.0);
  CHECK_THAT(message_of([&] { (void)integrator.advance(rest, 60.0, 1e60); }),
             Contains("gives c = kappa*shear/cos(theta_cm0) = 6.25e+55 1/s, above the verified 100 1/s"));
  CHECK_THAT(message_of([&] { (void)integrator.run(one_segment(600.0, 60.0, 1e60)); }),
             Contains("segment 0 ('') shear rate: 1e+60 1/s gives c"));
  // At the limit (1.6e6 1/s for series 1) the answer is the physical one: flocs dispersed, not
  // hydrated — hydration goes on at β, the quasi-steady aN x_d² = c x_f holds.
  const double g_max = dom::max_shear_c_per_s / r.kappa_over_cos;
  const PopulationStep st = integrator.advance(rest, 60.0, g_max);
  CHECK(st.state.x_h == Approx(r.beta_per_s * 660.0).epsilon(1e-9));
  CHECK(st.state.x_d > 0.9);
  CHECK(r.aN_per_s * st.state.x_d * st.state.x_d == Approx(r.c_per_s(g_max) * st.state.x_f).epsilon(1e-3));
  CHECK(st.stats.max_sum_correction <= 1e-14);
  // Times beyond 1e7 s after mixing.
  CHECK_THAT(message_of([&] { (void)integrator.advance(rest, 1e7, 1.0); }),
             Contains("beyond the verified 1e+07 s"));
  CHECK_THAT(message_of([&] { (void)integrator.run(one_segment(600.0, 1e300, 1.0)); }),
             Contains("beyond the verified 1e+07 s"));
  CHECK_THAT(message_of([&] { (void)integrator.run(one_segment(1e300, 1.0, 1.0)); }),
             Contains("t_start_s: must be a time in [0, 1e+07] s"));
}

TEST_CASE("numerical domain: a state whose sum is off beyond rounding is a failure, not renormalised") {
  PopulationStats stats;
  // What a lost mass of flocs looked like: x_h = 0.0194 left, x_d = x_f = 0.
  double y[population_dim] = {0.0194, 0.0, 0.0, 0.0};
  CHECK_THAT(message_of([&] { (void)detail::clamp_state(450.0, y, stats); }),
             Contains("the fractions at t = 450 s do not sum to 1 (x_h 0.0194, x_d 0, x_f 0, x_i 0, sum 0.0194)"));
  double negative[population_dim] = {0.5, 0.6, -0.1, 0.0};  // sums to 1, but x_f = -0.1
  CHECK_THAT(message_of([&] { (void)detail::clamp_state(2.0, negative, stats); }),
             Contains("had negatives clamped"));
  double nan_state[population_dim] = {0.5, std::numeric_limits<double>::quiet_NaN(), 0.5, 0.0};
  CHECK_THAT(message_of([&] { (void)detail::clamp_state(1.0, nan_state, stats); }),
             Contains("are not finite"));
  // Rounding is projected as before.
  double rounded[population_dim] = {0.25, 0.25, 0.5 + 4e-16, 0.0};
  const PopulationState s = detail::clamp_state(1.0, rounded, stats);
  CHECK(s.x_h + s.x_d + s.x_f == Approx(1.0).margin(1e-15));
}

TEST_CASE("numerical domain: a CVODE failure says where, with which inputs, and CVODE's own words") {
  const Rates r = series_rates(1);
  PopulationOptions o;
  o.max_steps = 5;  // forces CV_TOO_MUCH_WORK
  PopulationIntegrator integrator(r, o);
  Schedule s;
  s.t_start_s = 600.0;
  s.segments.push_back(constant_segment(30.0, 0.0, "rest"));
  s.segments.push_back(constant_segment(30.0, 10.0, "10 1/s"));
  const std::string m = message_of([&] { (void)integrator.run(s); });
  CHECK_THAT(m, Contains("population ODE failed in segment 2 of 2 ('10 1/s', 630 s to 660 s after mixing, "
                         "shear rate 10 1/s, c = 0.000625 1/s) solved by CVODE with aN = 5.39"));
  CHECK_THAT(m, Contains("rtol 1e-08, atol 1e-14"));
  CHECK_THAT(m, Contains("CVode failed: CV_TOO_MUCH_WORK (-1): CVode: At t = "));
  CHECK_THAT(m, Contains("mxstep steps taken before reaching tout"));
  // The integrator is usable again afterwards.
  o.max_steps = 200000;
  integrator.set_options(o);
  CHECK(state_is_physical(integrator.run(s).final_state()));
}
