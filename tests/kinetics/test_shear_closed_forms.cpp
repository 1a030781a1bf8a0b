// Shear closed forms Eqs 10, 11, 12 (printed and exact): audit A2, A3, B4, D3, P4, P5, P6, P9.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.hpp"
#include "kinetics/bond_stiffness.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"

using namespace thixodem::kinetics;

TEST_CASE("P4 exact Eq 12 meets its initial condition N_fa(0) = N_f(t0) to 1e-15 on the grid") {
  for (const auto u : {UnitReading::si, UnitReading::paper_table})
    for (int series = 1; series <= 3; ++series) {
      const Rates r = series_rates(series, u);
      for (const double t0_min : {0.0, 5.0, 10.0, 20.0, 30.0})
        for (const double g : {1.0, 10.0}) {
          const ShearClosedForm s = eq12_exact(r, t0_min * 60.0, 0.0, g);
          CHECK(std::fabs(s.x_fa_raw - x_f_eq4(r, t0_min * 60.0)) <= 1e-15);
        }
    }
}

TEST_CASE("P4 printed Eq 12 violates its initial condition: +6.7279e-5 N and -2.6335e-4 N (S1, si)") {
  const Rates r = series_rates(1);
  CHECK(eq12_printed(r, 0.0, 0.0, 1.0).x_fa_raw - x_f_eq4(r, 0.0) == Approx(6.7279e-5).margin(1e-9));
  CHECK(eq12_printed(r, 600.0, 0.0, 10.0).x_fa_raw - x_f_eq4(r, 600.0) == Approx(-2.6335e-4).margin(1e-8));
}

TEST_CASE("P5 printed vs exact Eq 12 at S1, t0 = 30 min, 10 1/s, t* = 300 s") {
  const Rates r = series_rates(1);
  const double pr = eq12_printed(r, 1800.0, 300.0, 10.0).x_fa_raw;
  const double ex = eq12_exact(r, 1800.0, 300.0, 10.0).x_fa_raw;
  CHECK(pr == Approx(0.7286732).margin(2e-7));
  CHECK(ex == Approx(0.7460087).margin(2e-7));
  CHECK(pr - ex == Approx(-0.0173355).margin(2e-7));
}

TEST_CASE("P6 Eq 10 - Eq 12 = (c t*^2/2)[c N_f(t0) + dN_f/dt] + O(t*^3) at S1, t0 = 10 min, 10 1/s, 1 s") {
  const Rates r = series_rates(1);
  const double diff = eq10_exponential(r, 600.0, 1.0, 10.0).x_fa_raw - eq12_exact(r, 600.0, 1.0, 10.0).x_fa_raw;
  CHECK(diff == Approx(1.75480e-7).epsilon(1e-3));
  const double c = r.c_per_s(10.0);
  const double predicted = c * 1.0 / 2.0 * (c * x_f_eq4(r, 600.0) + dx_f_eq4_dt(r, 600.0));
  CHECK(predicted == Approx(1.75520e-7).epsilon(1e-4));
  CHECK(diff == Approx(predicted).epsilon(1e-3));
}

TEST_CASE("P9 clamping: exact Eq 12 at S1, t0 = 0, 10 1/s, t* = 10 s is -0.0057845 N -> 0, k = k_0") {
  const KineticParameters p = paper_series(1);
  const ShearClosedForm s = eq12_exact(p, 0.0, 10.0, 10.0);
  CHECK(s.x_fa_raw == Approx(-0.0057845).margin(1e-7));
  CHECK(s.clamped);
  CHECK(s.x_fa == 0.0);
  const BondStiffness k = bond_stiffness_eq16_17(p, s.x_fa);
  CHECK(k.k_nt_N_per_m == 1000.0);
  CHECK(k.k_st_N_per_m == 400.0);
  // Printed Eq 12 and Eq 10 at t0 = 0: printed negative too, Eq 10 identically 0 (audit A3).
  CHECK(eq12_printed(p, 0.0, 10.0, 10.0).clamped);
  CHECK(eq10_exponential(p, 0.0, 10.0, 10.0).x_fa_raw == 0.0);
}

TEST_CASE("exact Eq 12 is the integral of Eq 11: its t*-derivative equals Eq 11's right-hand side") {
  for (int series = 1; series <= 3; ++series) {
    const Rates r = series_rates(series);
    for (const double t0 : {0.0, 300.0, 1800.0})
      for (const double ts : {0.5, 100.0}) {
        const double h = 1e-4;
        const double fd = (eq12_exact(r, t0, ts + h, 10.0).x_fa_raw - eq12_exact(r, t0, ts - h, 10.0).x_fa_raw) / (2.0 * h);
        CHECK(fd == Approx(eq11_rhs(r, t0, ts, 10.0)).epsilon(1e-6));
      }
  }
}

TEST_CASE("B4 table at 10 rpm (2.094 1/s), SI: exact / printed / exponential Eq 12 and Eq 10") {
  struct Row { int series; double t0_min, ts, exact, printed, expo; };
  const Row rows[] = {
      {1, 0, 10, -0.0012115, -0.0011681, 0}, {1, 5, 300, 0.94706, 0.94619, 0.94754},
      {1, 10, 60, 0.96429, 0.964, 0.96431}, {1, 30, 300, 0.88084, 0.87721, 0.88127},
      {2, 10, 300, 0.93525, 0.93393, 0.93585}, {3, 20, 60, 0.95217, 0.95184, 0.95218},
      {3, 0, 300, -0.031109, -0.031303, 0}};
  for (const Row& w : rows) {
    const Rates r = series_rates(w.series);
    const double g = 2.094;
    CHECK(eq12_exact(r, w.t0_min * 60, w.ts, g).x_fa_raw == Approx(w.exact).margin(1.5e-5 * std::max(1.0, std::fabs(w.exact))));
    CHECK(eq12_printed(r, w.t0_min * 60, w.ts, g).x_fa_raw == Approx(w.printed).margin(1.5e-5));
    CHECK(eq10_exponential(r, w.t0_min * 60, w.ts, g).x_fa_raw == Approx(w.expo).margin(1.5e-5));
  }
}

TEST_CASE("paper-table reading: exact Eq 12 0.7539/0.7299/0.6114, printed > 1 (impossible), S1 10 1/s") {
  const Rates r = series_rates(1, UnitReading::paper_table);
  const double exact[] = {0.7539, 0.7299, 0.6114};
  const double printed[] = {1.1868, 1.1556, 1.0056};
  const double ts[] = {10.0, 60.0, 300.0};
  for (int i = 0; i < 3; ++i) {
    CHECK(eq12_exact(r, 600.0, ts[i], 10.0).x_fa_raw == Approx(exact[i]).margin(1e-4));
    const ShearClosedForm p = eq12_printed(r, 600.0, ts[i], 10.0);
    CHECK(p.x_fa_raw == Approx(printed[i]).margin(1e-4));
    CHECK(p.x_fa_raw > 1.0);
    CHECK(p.clamped);                 // above x_f(t0): clamped to it
    CHECK(p.x_fa == p.x_f_t0);
  }
}

TEST_CASE("D3 Eq 12 crosses zero near t* = 1/c while Eq 10 stays positive (S1, t0 = 10 min)") {
  const Rates r = series_rates(1);
  for (const double g : {10.0, 100.0, 1000.0}) {
    const double t_cross = 1.0 / r.c_per_s(g);
    const ShearClosedForm late = eq12_exact(r, 600.0, 1.2 * t_cross, g);
    CHECK(late.clamped);
    CHECK(late.x_fa == 0.0);
    CHECK_FALSE(eq12_exact(r, 600.0, 0.5 * t_cross, g).clamped);
    const ShearClosedForm e10 = eq10_exponential(r, 600.0, 1.2 * t_cross, g);
    CHECK(e10.x_fa > 0.0);
    CHECK_FALSE(e10.clamped);
  }
}

TEST_CASE("Eq 11 right-hand side with the D2 clamp: no flocs are created past saturation") {
  const Rates r = series_rates(3, UnitReading::si, 35.0);
  const double t_late = 180.0 * 60.0;
  CHECK(eq11_rhs(r, t_late, 0.0, 10.0) > 0.0);               // raw: shear would create flocs
  CHECK(eq11_rhs(r, t_late, 0.0, 10.0, true) == 0.0);       // clamped
}

TEST_CASE("closed forms reject negative times and shear rates") {
  const Rates r = series_rates(1);
  CHECK_THROWS_AS(eq12_exact(r, -1.0, 1.0, 1.0), std::invalid_argument);
  CHECK_THROWS_AS(eq12_printed(r, 1.0, -1.0, 1.0), std::invalid_argument);
  CHECK_THROWS_AS(eq10_exponential(r, 1.0, 1.0, -1.0), std::invalid_argument);
  CHECK_THROWS_AS(eq12_exact(r, 1.0, std::nan(""), 1.0), std::invalid_argument);
}
