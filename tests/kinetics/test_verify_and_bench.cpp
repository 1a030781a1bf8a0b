// The verification use-case (verify_eq12), the state point (kinetics point) and the
// work–precision measurement as library functions.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "helpers.hpp"
#include "kinetics/state_point.hpp"
#include "kinetics/verify_eq12.hpp"
#include "kinetics/work_precision.hpp"

using namespace thixodem::kinetics;

TEST_CASE("verify eq12: the full default grid passes and the errata terms add up to printed - exact") {
  const Eq12VerifyReport rep = verify_eq12();
  INFO((rep.failures.empty() ? std::string() : rep.failures.front()));
  CHECK(rep.pass);
  CHECK(rep.points.size() == 3u * 5u * 7u * 3u * 2u);
  REQUIRE(rep.summaries.size() == 2);
  for (const Eq12ReadingSummary& s : rep.summaries) {
    CHECK(s.quadrature_vs_exact.value <= 1e-12);
    CHECK(s.cvode_vs_exact.value <= 1e-10);
    CHECK(s.initial_condition_exact.value <= 1e-15);
    CHECK(s.errata_sum_residual.value <= 1e-12);
    CHECK(s.initial_condition_printed.value > 1e-5);  // the printed form's defect (A2 #6)
  }
  // SI: the printed form is off by up to several % of N; paper-table: it exceeds N (impossible).
  CHECK(rep.summaries[0].printed_vs_exact.value > 0.0173);
  CHECK(rep.summaries[1].printed_above_one.value > 1.0);
  for (const Eq12NamedCheck& c : rep.audit_checks) {
    INFO(c.name << ": found " << c.found << ", expected " << c.expected);
    CHECK(c.pass);
  }
}

TEST_CASE("verify eq12 fails (with a reason) when a tolerance cannot be met") {
  Eq12VerifyOptions o;
  o.series = {1};
  o.t0_min = {10};
  o.tstar_s = {0, 300};
  o.shear_rate_per_s = {10};
  o.readings = {UnitReading::si};
  o.tol_cvode = 0.0;  // CVODE is never exact to the last bit
  o.cvode_rtol = 1e-6;
  const Eq12VerifyReport rep = verify_eq12(o);
  CHECK_FALSE(rep.pass);
  REQUIRE_FALSE(rep.failures.empty());
  CHECK(rep.failures.front().find("CVODE") != std::string::npos);
}

TEST_CASE("verify eq12 errata for P5 point: the missing N on the beta terms dominates") {
  Eq12VerifyOptions o;
  o.series = {1};
  o.t0_min = {30};
  o.tstar_s = {300};
  o.shear_rate_per_s = {10};
  o.readings = {UnitReading::si};
  const Eq12VerifyReport rep = verify_eq12(o);
  REQUIRE(rep.points.size() == 1);
  const Eq12GridPoint& g = rep.points[0];
  CHECK(g.printed - g.exact == Approx(-0.0173355).margin(2e-7));
  const Rates r = series_rates(1);
  const double c = r.c_per_s(10.0), b = r.beta_per_s;
  CHECK(g.err_beta_terms == Approx(-c * b * 300.0 * (2.0 * 1800.0 + 300.0) / 2.0).epsilon(1e-9));
  CHECK(std::fabs(g.err_beta_terms) > 10.0 * std::fabs(g.err_log_upper + g.err_log_lower));
  CHECK(g.err_log_lower == 0.0);  // N_d0 = N: the lower-log coefficient defect vanishes
}

TEST_CASE("state point (kinetics point): S1 t0 = 10 min, 10 1/s, t* = 300 s") {
  const StatePoint s = state_point(paper_series(1), 600.0, 300.0, 10.0);
  CHECK(s.rest.x_f == Approx(0.97191347524).epsilon(1e-9));
  CHECK(s.eq12_exact.x_fa == Approx(0.7910).margin(1e-4));
  CHECK(s.eq12_printed.x_fa == Approx(0.7842).margin(1e-4));
  CHECK(s.eq10.x_fa == Approx(0.8057).margin(1e-4));
  CHECK(s.ode_refloc.x_f == Approx(0.9479).margin(1e-4));
  CHECK(s.ode_norefloc.x_f == Approx(0.7932).margin(1e-4));
  CHECK(s.k.k_nt_N_per_m == Approx(4137.0).margin(0.1));
  CHECK_FALSE(s.clamped);
  const StatePoint z = state_point(paper_series(1), 0.0, 10.0, 10.0);
  CHECK(z.clamped);
  CHECK(z.eq12_exact.x_fa == 0.0);
  const StatePoint none = state_point(paper_series(1), 600.0, 0.0, 10.0);
  CHECK(none.ode_refloc.x_f == none.rest.x_f);
  CHECK_THROWS_AS(state_point(paper_series(1), -1.0, 0.0, 10.0), std::invalid_argument);
}

TEST_CASE("work-precision (short run): CVODE error falls with rtol and the reference is consistent") {
  WorkPrecisionOptions o;
  o.rtols = {1e-5, 1e-9};
  o.include_gsl = true;
  o.min_seconds_per_point = 0.0;
  o.min_repeats = 1;
  const WorkPrecisionReport rep = measure_work_precision(paper_series(1), default_work_precision_schedule(), o);
  CHECK(rep.reference_spread <= 1e-11);
  CHECK(rep.reference_error_vs_exact_rest <= 1e-11);
  auto find = [&](const std::string& method, double rtol) -> const WorkPrecisionRow* {
    for (const WorkPrecisionRow& row : rep.rows)
      if (row.method == method && row.rtol == rtol) return &row;
    return nullptr;
  };
  for (const WorkPrecisionRow& row : rep.rows) {
    if (row.rtol > 0.0) {
      INFO(row.method);
      if (row.method == "cvode-bdf+closed-form-shear") CHECK(row.steps == 0);  // no segment integrated
      else CHECK(row.steps > 0);
      CHECK(row.us_per_prediction > 0.0);
      CHECK(row.cpu_us_per_prediction > 0.0);
      CHECK(row.max_error < 1e-4);
    }
  }
  for (const char* method : {"cvode-bdf", "cvode-bdf-ode-rests"}) {
    const WorkPrecisionRow* loose = find(method, 1e-5);
    const WorkPrecisionRow* tight = find(method, 1e-9);
    INFO(method);
    REQUIRE(loose != nullptr);
    REQUIRE(tight != nullptr);
    CHECK(tight->max_error < loose->max_error);
    CHECK(tight->max_error < 1e-8);
    CHECK(tight->steps > loose->steps);
  }
  // The closed-form rest: one segment without steps, and exact at its end.
  const WorkPrecisionRow* with = find("cvode-bdf", 1e-9);
  const WorkPrecisionRow* without = find("cvode-bdf-ode-rests", 1e-9);
  CHECK(with->closed_form_segments == 1);
  CHECK(without->closed_form_segments == 0);
  CHECK(with->steps < without->steps);
  CHECK(with->error_vs_exact_rest <= 1e-15);
  CHECK(find("gsl-rk8pd", 1e-9)->closed_form_segments == 0);
  REQUIRE(find("closed-form rest segment", 0.0) != nullptr);
  CHECK(find("closed-form rest segment", 0.0)->max_error <= 1e-13);
  // Every segment in closed form: exact to the reference's own accuracy at every rtol.
  for (const double rtol : {1e-5, 1e-9}) {
    const WorkPrecisionRow* all = find("cvode-bdf+closed-form-shear", rtol);
    REQUIRE(all != nullptr);
    CHECK(all->closed_form_segments == 10);
    CHECK(all->max_error <= 1e-12);
  }
  REQUIRE(find("closed-form shear segment", 0.0) != nullptr);
  CHECK(find("closed-form shear segment", 0.0)->max_error <= 1e-13);
  CHECK(rep.rows.size() == 2u * 6u + 6u);  // 6 integrator rows × 2 rtols + 6 closed forms
}
