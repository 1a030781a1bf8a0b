// Eqs 14–17 and the paper's series: audit B5/P11 (discrete counts), P10 (stiffness), B4 κ.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.hpp"
#include "kinetics/bond_stiffness.hpp"
#include "kinetics/discrete_classes.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"

using namespace thixodem::kinetics;

TEST_CASE("P11 Eq 15 largest-remainder counts: S1 t0 = 10 min, N* = 5903 -> (164, 5737, 2)") {
  const RestState s = rest_state(series_rates(1), 600.0);
  const DiscreteCounts c = discrete_counts_eq15(5903, s.x_h, s.x_f, s.x_d);
  CHECK(c.clumped == 164);
  CHECK(c.flocculated == 5737);
  CHECK(c.dispersed == 2);
  CHECK(c.clumped + c.flocculated + c.dispersed == 5903);
}

TEST_CASE("B5 more Eq 15 examples: N* = 4378 at 10 min, 5903 at 30 min and at t0 = 0") {
  const Rates r = series_rates(1);
  const RestState s10 = rest_state(r, 600.0);
  const DiscreteCounts a = discrete_counts_eq15(4378, s10.x_h, s10.x_f, s10.x_d);
  CHECK((a.clumped == 122 && a.flocculated == 4255 && a.dispersed == 1));
  const RestState s30 = rest_state(r, 1800.0);
  const DiscreteCounts b = discrete_counts_eq15(5903, s30.x_h, s30.x_f, s30.x_d);
  CHECK((b.clumped == 492 && b.flocculated == 5410 && b.dispersed == 1));
  const RestState s0 = rest_state(r, 0.0);
  const DiscreteCounts z = discrete_counts_eq15(5903, s0.x_h, s0.x_f, s0.x_d);
  CHECK((z.clumped == 0 && z.flocculated == 0 && z.dispersed == 5903));
}

TEST_CASE("Eq 15 sums to N* exactly for many states (largest remainder never loses a particle)") {
  const Rates r = series_rates(2);
  for (long n_star : {1L, 7L, 100L, 4378L, 5903L, 100000L})
    for (double t = 0.0; t <= 3600.0; t += 97.0)
      for (const double g : {0.0, 10.0, 100.0}) {
        const double x_fa = eq12_exact(r, t, 120.0, g).x_fa;
        const double x_ha = rest_state(r, t + 120.0).x_h;
        const double x_da = x_da_eq14(x_ha, x_fa);
        const DiscreteCounts c = discrete_counts_eq15(n_star, x_ha, x_fa, std::max(0.0, x_da));
        CHECK(c.clumped + c.flocculated + c.dispersed == n_star);
        CHECK((c.clumped >= 0 && c.flocculated >= 0 && c.dispersed >= 0));
      }
  CHECK_THROWS_AS(discrete_counts_eq15(-1, 0.1, 0.8, 0.1), std::invalid_argument);
  CHECK_THROWS_AS(discrete_counts_eq15(10, -0.1, 0.8, 0.1), std::invalid_argument);
  CHECK_THROWS_AS(discrete_counts_eq15(10, 0.0, 0.0, 0.0), std::invalid_argument);
}

TEST_CASE("P10 Eqs 16-17 at rest, t0 = 10 min: S1 (4854.61, 1668.35), S2 (494.99, 131.00), S3 (358.45, 70.90)") {
  struct Row { int series; double k_nt, k_st; };
  const Row rows[] = {{1, 4854.61, 1668.35}, {2, 494.99, 131.00}, {3, 358.45, 70.90}};
  for (const Row& w : rows) {
    const KineticParameters p = paper_series(w.series);
    const BondStiffness k = bond_stiffness_eq16_17(p, rest_state(p, 600.0).x_f);
    CHECK(k.k_nt_N_per_m == Approx(w.k_nt).margin(0.01));
    CHECK(k.k_st_N_per_m == Approx(w.k_st).margin(0.01));
  }
  CHECK_THROWS_AS(bond_stiffness_eq16_17(paper_series(1), 1.5), std::invalid_argument);
}

TEST_CASE("B4 stiffness after shear: S1 t0 = 10 min, 10 1/s, t* = 300 s -> N_fa/N 0.79097, k 4137.0/1432.2") {
  const KineticParameters p = paper_series(1);
  const ShearClosedForm s = eq12_exact(p, 600.0, 300.0, 10.0);
  CHECK(s.x_fa == Approx(0.79097).margin(1e-5));
  const BondStiffness k = bond_stiffness_eq16_17(p, s.x_fa);
  CHECK(k.k_nt_N_per_m == Approx(4137.0).margin(0.05));
  CHECK(k.k_st_N_per_m == Approx(1432.2).margin(0.05));
}

TEST_CASE("paper series: Tables 2 and 4 values, kappa = lambda / A_cm, merged Table 2 cells") {
  const double kappa[] = {6.25e-5, 5e-16 / 7.5e-12, 5e-5};
  const double E[] = {44977, 36593, 53972};
  const double t_i[] = {360, 420, 480};
  for (int s = 1; s <= 3; ++s) {
    const KineticParameters p = paper_series(s);
    CHECK(p.kappa == Approx(kappa[s - 1]).epsilon(1e-12));
    CHECK(*p.E_J_per_mol == E[s - 1]);
    CHECK(p.t_i_min == t_i[s - 1]);
    CHECK(p.T_C == 20.0);
    CHECK(p.N == 5e17);
    CHECK(p.N_d0 == p.N);
    CHECK(p.eta_Pa_s == 1e-3);
    CHECK(p.cos_theta_cm0 == 1.0);
    CHECK(p.units == UnitReading::si);
    CHECK(parameter_problems(p).empty());
  }
  CHECK(paper_series(2).kappa == Approx(6.667e-5).epsilon(1e-4));
  CHECK(paper_table2(3).rest_interval_min == 10.0);
  CHECK(paper_series(2).dk_s_N_per_m == 83.0);
  CHECK_THROWS_AS(paper_series(4), std::invalid_argument);
}
