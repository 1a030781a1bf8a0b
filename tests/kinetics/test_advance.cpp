// Continuing from a state: PopulationIntegrator::run(start, schedule) and advance(from, Δt, γ̇),
// the step of the coupled kinetics ↔ DEM loop. Bit-identity with run() (one segment, and a chain
// over the same segment boundaries), agreement of a chain with one long segment within the BDF
// global error, per-call statistics and the refusal of bad arguments.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "kinetics/rest_segment.hpp"
#include "kinetics/rest_state.hpp"

using namespace thixodem::kinetics;

namespace {

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

bool same_bits(const PopulationState& a, const PopulationState& b) {
  return bits(a.t_s) == bits(b.t_s) && bits(a.x_h) == bits(b.x_h) && bits(a.x_d) == bits(b.x_d) &&
         bits(a.x_f) == bits(b.x_f) && bits(a.x_d_inert) == bits(b.x_d_inert);
}

void check_same_stats(const PopulationStats& a, const PopulationStats& b) {
  CHECK(a.steps == b.steps);
  CHECK(a.rhs_evals == b.rhs_evals);
  CHECK(a.jac_evals == b.jac_evals);
  CHECK(a.err_test_fails == b.err_test_fails);
  CHECK(a.nonlin_iters == b.nonlin_iters);
  CHECK(a.reinits == b.reinits);
  CHECK(a.closed_form_segments == b.closed_form_segments);
  CHECK(a.closed_form_fallbacks == b.closed_form_fallbacks);
  CHECK(a.negative_clamps == b.negative_clamps);
  CHECK(bits(a.max_negative_clamped) == bits(b.max_negative_clamped));
  CHECK(bits(a.max_sum_correction) == bits(b.max_sum_correction));
}

struct Variant {
  const char* name;
  PopulationOptions options;
};

// Every path a segment can take: closed-form rest (default), CVODE at rest, closed-form shear,
// the inert pool (x_d_inert > 0), the proportional draw.
std::vector<Variant> variants() {
  std::vector<Variant> v;
  v.push_back({"default (closed-form rests)", PopulationOptions{}});
  PopulationOptions o;
  o.closed_form_rests = false;
  v.push_back({"CVODE only", o});
  o = PopulationOptions{};
  o.closed_form_shear = true;
  v.push_back({"closed-form shear", o});
  o = PopulationOptions{};
  o.reflocculate = false;
  v.push_back({"no reflocculation", o});
  o = PopulationOptions{};
  o.hydration_draw = HydrationDraw::proportional;
  v.push_back({"proportional draw", o});
  return v;
}

Schedule one_segment(double t_start_s, double dt_s, double shear_rate_per_s) {
  Schedule s;
  s.t_start_s = t_start_s;
  s.segments.push_back(constant_segment(dt_s, shear_rate_per_s));
  return s;
}

// Start states: the mixing state (t = 0: the stiff Brownian transient ahead), the rest state at
// 10 min, and a state after 30 s at 1000 1/s without reflocculation (x_d_inert = 0.85: the
// reload of the mobile pool y_d = x_d − x_d_inert is not exact in rounding).
std::vector<PopulationState> start_states(const Rates& r) {
  std::vector<PopulationState> s{initial_population_state(r, 0.0), initial_population_state(r, 600.0)};
  PopulationOptions o;
  o.reflocculate = false;
  PopulationIntegrator sheared(r, o);
  s.push_back(sheared.final_state(one_segment(600.0, 30.0, 1000.0)));
  return s;
}

// f() throws std::invalid_argument whose message contains `says`.
template <class F>
void check_refused(F&& f, const std::string& says) {
  try {
    f();
    FAIL_CHECK("no exception; expected std::invalid_argument saying: " << says);
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(std::string(e.what()), Catch::Matchers::Contains(says));
  }
}

}  // namespace

TEST_CASE("advance from a state is bit-identical to run() of one segment from that state") {
  const Rates r = series_rates(1);
  const std::vector<PopulationState> starts = start_states(r);
  REQUIRE(starts.back().x_d_inert > 0.5);
  for (const Variant& v : variants()) {
    INFO(v.name);
    PopulationIntegrator by_run(r, v.options);
    PopulationIntegrator by_advance(r, v.options);
    for (const PopulationState& from : starts)
      for (const double g : {0.0, 0.1, 10.0, 1000.0})
        for (const double dt : {1e-3, 60.0}) {
          INFO("t_s " << from.t_s << ", shear " << g << " 1/s, dt " << dt << " s");
          // Some other work first: no solver history may carry into the next call.
          (void)by_advance.advance(starts[1], 7.0, 3.0);
          const PopulationStep step = by_advance.advance(from, dt, g);
          const PopulationResult res = by_run.run(from, one_segment(from.t_s, dt, g));
          CHECK(same_bits(step.state, res.final_state()));
          check_same_stats(step.stats, res.stats);
          CHECK(step.state.t_s == from.t_s + dt);
          // The path taken is the one run() takes: a closed-form rest or a CVODE segment.
          CHECK(step.stats.reinits + step.stats.closed_form_segments == 1);
        }
  }
}

TEST_CASE("run() from the mixing state or the rest closed form equals its default start") {
  const Rates r = series_rates(2);
  for (const Variant& v : variants()) {
    INFO(v.name);
    PopulationIntegrator a(r, v.options), b(r, v.options);
    for (const double t0 : {0.0, 600.0}) {
      const Schedule s = one_segment(t0, 30.0, 10.0);
      const std::vector<double> outputs{t0 + 1.0, t0 + 10.0};
      const PopulationResult by_default = a.run(s, outputs);
      const PopulationResult by_state = b.run(initial_population_state(r, t0), s, outputs);
      REQUIRE(by_default.samples.size() == by_state.samples.size());
      for (std::size_t i = 0; i < by_default.samples.size(); ++i)
        CHECK(same_bits(by_default.samples[i].state, by_state.samples[i].state));
      check_same_stats(by_default.stats, by_state.stats);
      CHECK(same_bits(b.advance(initial_population_state(r, t0), 30.0, 10.0).state,
                      by_default.final_state()));
    }
  }
}

TEST_CASE("a chain of advance calls is bit-identical to run() over the same segment boundaries") {
  // A coupled run with the DEM replaced by a fixed shear-rate history: macro steps of 1 ms in the
  // stiff transient after mixing, rests, and shear from 0.1 to 1000 1/s, as a scenario whose
  // segments are the macro steps would give them to `thixodem kinetics`.
  std::vector<std::pair<double, double>> steps;  // (Δt s, γ̇ 1/s)
  for (int i = 0; i < 20; ++i) steps.emplace_back(1e-3, 0.0);
  for (int i = 0; i < 20; ++i) steps.emplace_back(1e-3, 10.0);
  for (int i = 0; i < 5; ++i) steps.emplace_back(60.0, 0.0);
  for (int i = 0; i < 3; ++i) steps.emplace_back(60.0, 0.1);
  for (int i = 0; i < 50; ++i) steps.emplace_back(0.01, 1000.0);
  for (int i = 0; i < 4; ++i) steps.emplace_back(7.5, 2.094);
  steps.emplace_back(60.0, 0.0);
  steps.emplace_back(0.5, 100.0);
  const Rates r = series_rates(1);
  for (const Variant& v : variants())
    for (const bool from_state : {false, true}) {
      INFO(v.name << (from_state ? ", from a sheared state at 630 s" : ", from mixing"));
      PopulationState start = initial_population_state(r, 0.0);
      if (from_state) start = start_states(r).back();
      Schedule s;
      s.t_start_s = start.t_s;
      std::vector<double> outputs;  // outputs inside segments change nothing at their ends
      for (const auto& [dt, g] : steps) {
        outputs.push_back(s.t_end_s() + 0.25 * dt);
        s.segments.push_back(constant_segment(dt, g));
      }
      PopulationIntegrator by_run(r, v.options), by_advance(r, v.options);
      const PopulationResult res = from_state ? by_run.run(start, s, outputs) : by_run.run(s, outputs);
      // Without the outputs inside the segments: the same segment ends (outputs only read the
      // solution), and the statistics of the same projections as the chain's.
      const PopulationResult plain = from_state ? by_run.run(start, s) : by_run.run(s);
      REQUIRE(plain.samples.size() == steps.size() + 1);
      PopulationState state = start;
      PopulationStats sum;
      std::size_t k = 0;
      std::size_t mismatches = 0;
      // The segment-end samples, in order (an output inside a segment has t below its end).
      std::vector<PopulationState> ends;
      {
        double t = s.t_start_s;
        std::size_t seg = 0;
        for (const PopulationSample& smp : res.samples) {
          if (seg < s.segments.size() && smp.segment == static_cast<int>(seg) &&
              smp.state.t_s == t + s.segments[seg].duration_s) {
            ends.push_back(smp.state);
            t += s.segments[seg].duration_s;
            ++seg;
          }
        }
      }
      REQUIRE(ends.size() == steps.size());
      for (const auto& [dt, g] : steps) {
        const PopulationStep st = by_advance.advance(state, dt, g);
        if (!same_bits(st.state, ends[k])) ++mismatches;
        if (!same_bits(st.state, plain.samples[k + 1].state)) ++mismatches;
        state = st.state;
        sum.steps += st.stats.steps;
        sum.rhs_evals += st.stats.rhs_evals;
        sum.jac_evals += st.stats.jac_evals;
        sum.reinits += st.stats.reinits;
        sum.closed_form_segments += st.stats.closed_form_segments;
        sum.closed_form_fallbacks += st.stats.closed_form_fallbacks;
        sum.negative_clamps += st.stats.negative_clamps;
        sum.max_negative_clamped = std::max(sum.max_negative_clamped, st.stats.max_negative_clamped);
        sum.max_sum_correction = std::max(sum.max_sum_correction, st.stats.max_sum_correction);
        ++k;
      }
      CHECK(mismatches == 0);
      CHECK(same_bits(state, res.final_state()));
      // The run's statistics are the chain's: the same work, the same projections.
      CHECK(sum.steps == plain.stats.steps);
      CHECK(sum.steps == res.stats.steps);  // outputs add no step
      CHECK(sum.rhs_evals == plain.stats.rhs_evals);
      CHECK(sum.jac_evals == plain.stats.jac_evals);
      CHECK(sum.reinits == plain.stats.reinits);
      CHECK(sum.closed_form_segments == plain.stats.closed_form_segments);
      CHECK(sum.closed_form_fallbacks == plain.stats.closed_form_fallbacks);
      CHECK(sum.negative_clamps == plain.stats.negative_clamps);
      CHECK(bits(sum.max_negative_clamped) == bits(plain.stats.max_negative_clamped));
      CHECK(bits(sum.max_sum_correction) == bits(plain.stats.max_sum_correction));
    }
}

namespace {

// ‖a − b‖₁ over the four integrated fractions (x_h, mobile x_d, x_f, x_i).
double l1_difference(const PopulationState& a, const PopulationState& b) {
  return std::fabs(a.x_h - b.x_h) + std::fabs((a.x_d - a.x_d_inert) - (b.x_d - b.x_d_inert)) +
         std::fabs(a.x_f - b.x_f) + std::fabs(a.x_d_inert - b.x_d_inert);
}

}  // namespace

TEST_CASE("a chain of advance calls at constant shear agrees with one long segment within the BDF error bound") {
  // The bound (docs/KINETICS.md, "Continuing from a state"). Off the smoothed switches (flocs and
  // free material ≫ 1e-6) the Jacobian of the ODE is a Metzler matrix with zero column sums
  // (off-diagonal ≥ 0, every column sums to 0: conservation), so the ODE is non-expansive in the
  // 1-norm and a global error is at most the sum of the local errors committed. CVODE accepts a
  // step when its estimated local error has WRMS norm ≤ 1 with weights rtol|x_i| + atol, i.e.
  // |e_i| ≤ 2 (rtol|x_i| + atol) for 4 components, ‖e‖₁ ≤ 2 (rtol + 4 atol) as Σ x_i = 1. A
  // closed-form segment differs from the ODE by at most rest_segment_max_deviation. Hence, with
  // S steps and C closed-form segments in each integration,
  //     ‖x_chain − x_one‖₁ ≤ 2 (S_chain + S_one)(rtol + 4 atol) + (C_chain + C_one)·1e-9.
  // Restarts cost accuracy: every call starts BDF again at order 1 with steps at the tolerance,
  // so 1000 calls of 1 ms take 40× the steps of one 1 s segment and drift 100× further from it.
  // Checked at every chain boundary (the long segment through CVODE's dense output there).
  const Rates r = series_rates(1);
  double worst_ratio = 0.0;
  for (const Variant& v : variants()) {
    if (v.options.closed_form_shear || v.options.hydration_draw == HydrationDraw::proportional) continue;
    for (const double rtol : {1e-8, 1e-10}) {
      PopulationOptions o = v.options;
      o.rtol = rtol;
      PopulationIntegrator chain(r, o), one(r, o);
      for (const double t0 : {0.0, 600.0})
        for (const double g : {0.0, 0.1, 1.0, 10.0, 100.0, 1000.0})
          for (const auto& [n, dt] : {std::pair<int, double>{1000, 1e-3}, {5, 60.0}}) {
            INFO(v.name << ", rtol " << rtol << ", t0 " << t0 << " s, shear " << g << " 1/s, "
                        << n << " x " << dt << " s");
            PopulationState s = initial_population_state(r, t0);
            std::vector<PopulationState> boundaries;
            long steps = 0, closed = 0;
            for (int i = 0; i < n; ++i) {
              const PopulationStep st = chain.advance(s, dt, g);
              s = st.state;
              steps += st.stats.steps;
              closed += st.stats.closed_form_segments;
              boundaries.push_back(s);
            }
            std::vector<double> times;
            for (std::size_t i = 0; i + 1 < boundaries.size(); ++i) times.push_back(boundaries[i].t_s);
            const PopulationResult res = one.run(one_segment(t0, s.t_s - t0, g), times);
            REQUIRE(res.samples.size() == boundaries.size() + 1);
            const double bound =
                2.0 * static_cast<double>(steps + res.stats.steps) * (o.rtol + 4.0 * o.atol) +
                static_cast<double>(closed + res.stats.closed_form_segments) * rest_segment_max_deviation;
            double diff = 0.0;
            for (std::size_t i = 0; i < boundaries.size(); ++i)
              diff = std::max(diff, l1_difference(boundaries[i], res.samples[i + 1].state));
            INFO("difference " << diff << ", bound " << bound);
            CHECK(diff <= bound);
            worst_ratio = std::max(worst_ratio, diff / bound);
          }
    }
  }
  // Measured: the largest difference is 0.026 of its bound (1000 x 1 ms from mixing).
  CHECK(worst_ratio > 0.0);
}

TEST_CASE("advance reports what each call did: its own steps, closed forms and clamps") {
  const Rates r = series_rates(1);
  PopulationIntegrator integrator(r, PopulationOptions{});
  const PopulationState mixing = initial_population_state(r, 0.0);
  const PopulationStep rest = integrator.advance(mixing, 1.0, 0.0);  // closed-form rest
  CHECK(rest.stats.closed_form_segments == 1);
  CHECK(rest.stats.reinits == 0);
  CHECK(rest.stats.steps == 0);
  CHECK(rest.stats.negative_clamps == 0);
  const PopulationStep shear = integrator.advance(rest.state, 1.0, 10.0);  // CVODE
  CHECK(shear.stats.closed_form_segments == 0);
  CHECK(shear.stats.reinits == 1);
  CHECK(shear.stats.steps > 0);
  CHECK(shear.stats.rhs_evals > 0);
  CHECK(shear.stats.max_sum_correction <= 1e-15);
  // The next call's counters start again from zero.
  const PopulationStep again = integrator.advance(shear.state, 1.0, 0.0);
  CHECK(again.stats.steps == 0);
  CHECK(again.stats.reinits == 0);
  CHECK(integrator.last_stats().closed_form_segments == 1);

  // A clamp is reported by the call that made it: hydration saturating at 35 °C (S3), where
  // CVODE's steps overshoot the corner x_f = x_d = 0 by rounding-level negatives.
  KineticParameters p = paper_series(3);
  p.T_C = 35.0;
  const Rates hot = derive_rates(p);
  PopulationOptions o;
  o.closed_form_rests = false;
  PopulationIntegrator saturating(hot, o);
  PopulationState s = initial_population_state(hot, 0.0);
  Schedule same_steps;
  long clamps = 0;
  double largest = 0.0;
  while (s.t_s < 180.0 * 60.0) {
    const PopulationStep st = saturating.advance(s, 60.0, 0.0);
    clamps += st.stats.negative_clamps;
    largest = std::max(largest, st.stats.max_negative_clamped);
    CHECK(state_is_physical(st.state));
    s = st.state;
    same_steps.segments.push_back(constant_segment(60.0, 0.0));
  }
  CHECK(s.x_h == Approx(1.0).margin(1e-9));
  CHECK(clamps > 0);  // deterministic: the same steps every time
  CHECK(largest <= 1e-12);
  const PopulationResult res = PopulationIntegrator(hot, o).run(same_steps);
  CHECK(res.stats.negative_clamps == clamps);
  CHECK(bits(res.stats.max_negative_clamped) == bits(largest));
}

TEST_CASE("advance refuses bad arguments with std::invalid_argument naming the argument") {
  const Rates r = series_rates(1);
  PopulationIntegrator integrator(r, PopulationOptions{});
  const PopulationState ok = initial_population_state(r, 600.0);
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const double dt : {0.0, -1.0, inf, nan})
    check_refused([&] { (void)integrator.advance(ok, dt, 1.0); }, "dt_s");
  // Δt below the spacing of doubles at t: t + Δt == t.
  check_refused([&] { (void)integrator.advance(ok, 1e-14, 1.0); }, "does not advance t_s");
  for (const double g : {-1e-3, inf, nan})
    check_refused([&] { (void)integrator.advance(ok, 1.0, g); }, "shear_rate_per_s");
  auto with = [&](auto change) {
    PopulationState s = ok;
    change(s);
    return s;
  };
  const struct {
    PopulationState state;
    const char* says;
  } bad[] = {
      {with([](PopulationState& s) { s.x_f = -1e-3; s.x_h += 1e-3; }), "x_f: must be a finite fraction >= 0"},
      {with([&](PopulationState& s) { s.x_d = nan; }), "x_d: must be a finite fraction >= 0"},
      {with([&](PopulationState& s) { s.x_h = inf; }), "x_h: must be a finite fraction >= 0"},
      {with([](PopulationState& s) { s.x_d_inert = -1e-20; }), "x_d_inert: must be a finite fraction"},
      {with([](PopulationState& s) { s.x_d_inert = s.x_d * 2.0; }), "cannot exceed x_d"},
      {with([](PopulationState& s) { s.x_f += 1e-9; }), "must sum to 1 within 1e-12"},
      {with([](PopulationState& s) { s.x_f *= 0.5; }), "must sum to 1"},
      {with([](PopulationState& s) { s.t_s = -1.0; }), "t_s: must be finite and >= 0"},
      {with([&](PopulationState& s) { s.t_s = nan; }), "t_s: must be finite and >= 0"},
  };
  for (const auto& b : bad) {
    INFO(b.says);
    check_refused([&] { (void)integrator.advance(b.state, 1.0, 1.0); }, b.says);
    check_refused([&] { (void)integrator.run(b.state, one_segment(b.state.t_s, 1.0, 1.0)); }, "population state");
  }
  // Rounding-level sums are accepted (and projected).
  const PopulationState rounded = with([](PopulationState& s) { s.x_f += 4e-13; });
  const PopulationStep st = integrator.advance(rounded, 1.0, 0.0);
  CHECK(std::fabs(st.state.x_h + st.state.x_d + st.state.x_f - 1.0) <= 1e-15);
  CHECK(st.stats.max_sum_correction == Approx(4e-13).epsilon(1e-3));
  // run() from a state: the schedule must start where the state is.
  check_refused([&] { (void)integrator.run(ok, one_segment(0.0, 1.0, 1.0)); }, "must equal the start state's t_s");
  // After a refusal the integrator still works (nothing half-done).
  CHECK(same_bits(integrator.advance(ok, 1.0, 1.0).state,
                  PopulationIntegrator(r, PopulationOptions{}).advance(ok, 1.0, 1.0).state));
}
