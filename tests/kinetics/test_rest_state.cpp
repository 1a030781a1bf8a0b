// Rest closed forms Eqs 1, 3 (with its time factor), 4: audit A1, B2, B3, D2, D4, P1, P2, P9.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.hpp"
#include "kinetics/activation.hpp"
#include "kinetics/constants.hpp"
#include "kinetics/rest_state.hpp"

using namespace thixodem::kinetics;

TEST_CASE("P1 rest state at t0 = 10 min (series 1)") {
  const RestState s = rest_state(series_rates(1), 600.0);
  CHECK_FALSE(s.clamped);
  CHECK(s.x_h == Approx(0.0277777778).epsilon(1e-9));
  CHECK(s.x_d == Approx(3.0874698e-4).epsilon(1e-7));
  CHECK(s.x_f == Approx(0.97191347524).epsilon(1e-9));
}

TEST_CASE("P1 conservation x_h + x_d + x_f = 1 to 1e-15 on the t0 grid, all series and readings") {
  for (const auto u : {UnitReading::si, UnitReading::paper_table})
    for (int series = 1; series <= 3; ++series) {
      const Rates r = series_rates(series, u);
      for (const double t0_min : {0.0, 5.0, 10.0, 20.0, 30.0}) {
        const RestState s = rest_state(r, t0_min * 60.0);
        CHECK(std::fabs(s.x_h + s.x_d + s.x_f - 1.0) <= 1e-15);
      }
    }
}

TEST_CASE("P2 Eq 3 with its time factor obeys dN_d/dt = -(8kT/3eta) N_d^2 at t = 1 s (T in kelvin)") {
  const Rates r = series_rates(1);
  const double h = 1e-4;
  const double dxd = (x_d_eq3(r, 1.0 + h) - x_d_eq3(r, 1.0 - h)) / (2.0 * h);
  const double a = 8.0 * constants::k_B_J_per_K * (20.0 + 273.15) / (3.0 * 1e-3);  // m^3/s
  const double N = 5e17;
  const double N_d = N * x_d_eq3(r, 1.0);
  CHECK(N * dxd == Approx(-a * N_d * N_d).epsilon(1e-6));
  // The printed Eq 3 has no time in it: a constant, equal to Eq 3 at t = 1 s.
  CHECK(x_d_eq3_printed(r) == Approx(x_d_eq3(r, 1.0)).epsilon(1e-14));
  CHECK(x_d_eq3_printed(r) == Approx(0.1563).margin(1e-4));
}

TEST_CASE("B3 rest-state tables, SI reading, series 1-3") {
  struct Row { int series; double t0_min, x_h, x_d, x_f; };
  const Row rows[] = {
      {1, 5, 0.013889, 6.1730e-04, 0.98549}, {1, 10, 0.027778, 3.0875e-04, 0.97191},
      {1, 20, 0.055556, 1.5440e-04, 0.94429}, {1, 30, 0.083333, 1.0294e-04, 0.91656},
      {2, 5, 0.011905, 6.1730e-04, 0.98748}, {2, 10, 0.02381, 3.0875e-04, 0.97588},
      {2, 20, 0.047619, 1.5440e-04, 0.95223}, {2, 30, 0.071429, 1.0294e-04, 0.92847},
      {3, 5, 0.010417, 6.1730e-04, 0.98897}, {3, 10, 0.020833, 3.0875e-04, 0.97886},
      {3, 20, 0.041667, 1.5440e-04, 0.95818}, {3, 30, 0.0625, 1.0294e-04, 0.9374}};
  for (const Row& w : rows) {
    const RestState s = rest_state(series_rates(w.series), w.t0_min * 60.0);
    CHECK(s.x_h == Approx(w.x_h).margin(6e-7));
    CHECK(s.x_d == Approx(w.x_d).epsilon(2e-4));
    CHECK(s.x_f == Approx(w.x_f).margin(6e-6));
  }
  const RestState s0 = rest_state(series_rates(1), 0.0);
  CHECK(s0.x_h == 0.0);
  CHECK(s0.x_d == 1.0);
  CHECK(s0.x_f == 0.0);
}

TEST_CASE("B3 rest-state tables, paper-table reading (t in min, T in °C inside kT)") {
  struct Row { int series; double t0_min, x_h, x_d, x_f; };
  const Row rows[] = {
      {1, 5, 0.013889, 0.35201, 0.63411}, {1, 10, 0.027778, 0.2136, 0.75863},
      {1, 20, 0.055556, 0.11957, 0.82488}, {1, 30, 0.083333, 0.083021, 0.83365},
      {2, 10, 0.02381, 0.2136, 0.76259}, {3, 30, 0.0625, 0.083021, 0.85448}};
  for (const Row& w : rows) {
    const RestState s = rest_state(series_rates(w.series, UnitReading::paper_table), w.t0_min * 60.0);
    CHECK(s.x_h == Approx(w.x_h).margin(6e-7));
    CHECK(s.x_d == Approx(w.x_d).margin(6e-6));
    CHECK(s.x_f == Approx(w.x_f).margin(6e-6));
  }
}

TEST_CASE("D4 Eq 4 keeps its digits near t -> 0: t = 1e-9 s and 1e-12 s") {
  const Rates r = series_rates(1);
  for (const double t : {1e-9, 1e-12, 1e-15}) {
    // Reference in long double from the series z - z^2 + z^3 (z = aN t) minus beta t.
    const long double z = static_cast<long double>(r.aN_per_s) * static_cast<long double>(t);
    const long double ref = z - z * z + z * z * z - static_cast<long double>(r.beta_per_s) * static_cast<long double>(t);
    CHECK(std::fabs(x_f_eq4(r, t) / static_cast<double>(ref) - 1.0) <= 1e-14);
    // The naive form 1 − βt − 1/(1+z) loses about 1e-16/z of relative accuracy.
    const RestState s = rest_state(r, t);
    CHECK_FALSE(s.clamped);
    CHECK(s.x_f > 0.0);
    CHECK(std::fabs(s.x_h + s.x_d + s.x_f - 1.0) <= 1e-15);
  }
}

TEST_CASE("P9 hydration saturation at 35 °C: N_h reaches N at 146.49 min (series 1) and is clamped") {
  const Rates r = series_rates(1, UnitReading::si, 35.0);
  const double t_sat_s = 1.0 / r.beta_per_s;
  CHECK(t_sat_s / 60.0 == Approx(146.49).margin(0.005));
  const RestState before = rest_state(r, t_sat_s * (1.0 - 1e-3));
  CHECK_FALSE(before.clamped);
  const RestState after = rest_state(r, t_sat_s * (1.0 + 1e-6));
  CHECK(after.clamped);
  CHECK(after.clamp == RestClamp::hydration_saturated);
  CHECK(after.x_h == 1.0);
  CHECK(after.x_d == 0.0);
  CHECK(after.x_f == 0.0);
  CHECK(after.x_h_raw > 1.0);
  // Just before saturation the flocs run out first (x_d ≈ 2e-5 is still dispersed).
  const RestState exhausted = rest_state(r, t_sat_s * (1.0 - 1e-6));
  CHECK(exhausted.clamp == RestClamp::flocculated_exhausted);
  CHECK(exhausted.x_f == 0.0);
  CHECK(exhausted.x_f_raw < 0.0);
  CHECK(exhausted.x_h + exhausted.x_d == Approx(1.0).epsilon(1e-15));
}

TEST_CASE("B2 saturation times at 5/20/35 °C and D2 example (series 3, 35 °C, 180 min)") {
  struct Row { int series; double t5, t20, t35; };
  const Row rows[] = {{1, 975, 360, 146.5}, {2, 945, 420, 202.1}, {3, 1586, 480, 163.2}};
  for (const Row& w : rows) {
    CHECK(1.0 / series_rates(w.series, UnitReading::si, 5.0).beta_per_s / 60.0 == Approx(w.t5).margin(0.6));
    CHECK(1.0 / series_rates(w.series, UnitReading::si, 20.0).beta_per_s / 60.0 == Approx(w.t20).margin(1e-9));
    CHECK(1.0 / series_rates(w.series, UnitReading::si, 35.0).beta_per_s / 60.0 == Approx(w.t35).margin(0.06));
  }
  const RestState s = rest_state(series_rates(3, UnitReading::si, 35.0), 180.0 * 60.0);
  CHECK(s.x_h_raw == Approx(1.1031).margin(1e-4));
  CHECK(s.x_f_raw == Approx(-0.1031).margin(1e-4));
  CHECK(s.clamp == RestClamp::hydration_saturated);
  CHECK((s.x_h == 1.0 && s.x_d == 0.0 && s.x_f == 0.0));
}

TEST_CASE("Eq 4 derivative is the closed form's slope (central difference)") {
  const Rates r = series_rates(2);
  for (const double t : {0.5, 30.0, 600.0}) {
    const double h = 1e-5 * t;
    const double fd = (x_f_eq4(r, t + h) - x_f_eq4(r, t - h)) / (2.0 * h);
    CHECK(dx_f_eq4_dt(r, t) == Approx(fd).epsilon(1e-6));
  }
}
