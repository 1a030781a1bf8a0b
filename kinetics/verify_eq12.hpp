#pragma once
// The verification use-case `thixodem verify eq12` as a library function: over series × t0 ×
// t* × shear rate (and both unit readings) compare
//   printed Eq 12  |  exact Eq 12 (closed form)  |  GSL QAG quadrature of Eq 11  |  CVODE on Eq 11
// and report maximum deviations (with where they occur), the printed form's errata term by term
// (audit A2), the stated tolerances and a pass flag: pass ⇔ every |quadrature − exact| ≤
// tol_quadrature, every |CVODE − exact| ≤ tol_cvode, and the exact form meets its initial
// condition (|x_fa(0) − x_f(t0)| ≤ tol_initial), the errata terms explain printed − exact
// (residual ≤ tol_errata_residual), in every reading, and the audit's named values (P4, P5, A2,
// B4) are reproduced. Values compared are the RAW
// (unclamped) fractions: all four integrate the same unclamped RHS. Plain data; formatting is
// the caller's (app/cmd_verify.cpp).
#include <string>
#include <vector>

#include "kinetics/parameters.hpp"

namespace thixodem::kinetics {

struct Eq12VerifyOptions {
  std::vector<int> series{1, 2, 3};
  std::vector<double> t0_min{0, 5, 10, 20, 30};
  std::vector<double> tstar_s{0, 1, 10, 60, 120, 300, 600};
  std::vector<double> shear_rate_per_s{1, 10, 100};
  std::vector<UnitReading> readings{UnitReading::si, UnitReading::paper_table};
  double tol_quadrature = 1e-12;  // |Δ| in fractions of N (audit P3)
  double tol_cvode = 1e-10;       // CVODE at cvode_rtol integrates a quadrature: global error
  double tol_initial = 1e-15;     // audit P4
  double tol_errata_residual = 1e-12;  // |(printed − exact) − Σ errata terms|: the A2 table is complete
  double cvode_rtol = 1e-13;
  double cvode_atol = 1e-16;
};

struct Eq12GridPoint {
  int series = 0;
  UnitReading units = UnitReading::si;
  double t0_min = 0.0, tstar_s = 0.0, shear_rate_per_s = 0.0;
  double c_per_s = 0.0;
  double x_f_t0 = 0.0;            // rest state at t0 (raw Eq 4)
  double exact = 0.0;             // raw values (fractions of N)
  double printed = 0.0;
  double quadrature = 0.0;
  double quadrature_error_estimate = 0.0;
  double cvode = 0.0;
  double eq10 = 0.0;
  bool exact_would_clamp = false; // exact < 0 or > x_f(t0): the library's clamp would act
  bool printed_would_clamp = false;
  // printed − exact split into the audit A2 terms (fractions of N); their sum equals
  // printed − exact to rounding (errata_sum_residual).
  double err_beta_terms = 0.0;    // #1+#2: missing N on β t0 t* and β t*²/2: −c β t*(2t0+t*)(N−1)/(2N)
  double err_log_upper = 0.0;     // #3: −3cη(N−1)/(8kT N²) · ln U
  double err_log_lower = 0.0;     // #4: +3cη(N−N_d0)/(8kT N²) · ln L
  double errata_sum_residual = 0.0;
};

struct Eq12Extreme {
  double value = 0.0;             // max |Δ| (or signed extreme for printed − exact)
  int index = -1;                 // into Eq12VerifyReport::points
};

struct Eq12ReadingSummary {
  UnitReading units = UnitReading::si;
  Eq12Extreme quadrature_vs_exact;
  Eq12Extreme cvode_vs_exact;
  Eq12Extreme quadrature_vs_cvode;
  Eq12Extreme printed_vs_exact;          // max |printed − exact|
  Eq12Extreme initial_condition_exact;   // max |exact(t*=0) − x_f(t0)|
  Eq12Extreme initial_condition_printed; // max |printed(t*=0) − x_f(t0)| (the defect, #6)
  Eq12Extreme printed_above_one;         // max printed value (> 1 is impossible)
  Eq12Extreme errata_sum_residual;
  long points = 0;
  long exact_clamps = 0, printed_clamps = 0;
};

// A named check of the audit (P4, P5, …) with the value found.
struct Eq12NamedCheck {
  std::string name;       // e.g. "P5 printed − exact, S1 t0=30 min, 10 1/s, t*=300 s"
  double expected = 0.0;  // from the audit
  double found = 0.0;
  double tolerance = 0.0;
  bool pass = false;
};

struct Eq12VerifyReport {
  Eq12VerifyOptions options;
  std::vector<Eq12GridPoint> points;
  std::vector<Eq12ReadingSummary> summaries;   // one per reading
  std::vector<Eq12NamedCheck> audit_checks;    // P3/P4/P5 values re-derived
  bool pass = false;
  std::vector<std::string> failures;           // human-readable reasons when !pass
};

Eq12VerifyReport verify_eq12(const Eq12VerifyOptions& options = {});

const char* unit_reading_name(UnitReading u);  // "si", "paper-table"

}  // namespace thixodem::kinetics
