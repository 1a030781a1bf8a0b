// Eq 2 (activation energy) and Eq 5 (beta, temperature factor): audit B1, B2, P12.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.hpp"
#include "kinetics/activation.hpp"
#include "kinetics/constants.hpp"

using namespace thixodem::kinetics;

TEST_CASE("P12 Eq 2 with mass fractions gives 45 944.46 J/mol for series 1 (+2.15 % over Table 2)") {
  const KineticParameters p = paper_series(1);
  REQUIRE(p.mix.has_value());
  const double E = activation_energy_eq2(*p.mix);
  CHECK(E == Approx(45944.46).epsilon(1e-7));
  CHECK((E - 44977.0) / 44977.0 == Approx(0.0215).margin(5e-5));
  // As percent (9, 9) instead of fractions it is 12.9x too large (audit B1): fractions it is.
  MixDesign percent = *p.mix;
  percent.P_C3A = 9.0;
  percent.P_C4AF = 9.0;
  CHECK(activation_energy_eq2(percent) / 44977.0 == Approx(12.86).margin(0.01));
}

TEST_CASE("P12 Table 2 E3/E1 = 1.19999 = 1 + 0.40 * 0.50 (slag factor with the cement Blaine)") {
  const double e1 = *paper_series(1).E_J_per_mol;
  const double e3 = *paper_series(3).E_J_per_mol;
  CHECK(e3 / e1 == Approx(1.19999).margin(1e-5));
  const MixDesign m3 = *paper_series(3).mix;
  const MixDesign m1 = *paper_series(1).mix;
  CHECK(activation_energy_eq2(m3) / activation_energy_eq2(m1) == Approx(1.2).epsilon(1e-14));
}

TEST_CASE("Eq 2 fly-ash term: printed form needs 35.5 % CaO, Schindler-Folliard 4.5 % (audit B1)") {
  MixDesign m = *paper_series(2).mix;
  const double f_table = 36593.0 / 44977.0;  // 0.813594
  // printed factor 1 − 1.05·0.2·CaO/0.4 = f  →  CaO = (1 − f)·0.4/(1.05·0.2)
  const double cao_printed = (1.0 - f_table) * 0.40 / (1.05 * 0.20);
  CHECK(cao_printed == Approx(0.3551).margin(1e-4));
  m.P_FA_CaO = cao_printed;
  CHECK(activation_energy_eq2(m) / activation_energy_eq2(*paper_series(1).mix) == Approx(f_table).epsilon(1e-12));
  // Schindler–Folliard with the bundled 4.5 % CaO reproduces Table 2's E to 0.01 % when scaled
  // by Table 2's series-1 E (audit: 36 594 J/mol).
  const MixDesign m2 = *paper_series(2).mix;
  const double sf = activation_energy_eq2_schindler_folliard(m2) / activation_energy_eq2(*paper_series(1).mix);
  CHECK(44977.0 * sf == Approx(36594.0).margin(5.0));
}

TEST_CASE("P12 temperature factor f(35 °C, E = 44 977) = 2.457515 and f(20 °C) = 1 exactly") {
  CHECK(temperature_factor(44977.0, 35.0) == Approx(2.457515).epsilon(2e-7));
  CHECK(temperature_factor(44977.0, 20.0) == 1.0);
  CHECK(temperature_factor(36593.0, 20.0) == 1.0);
}

TEST_CASE("Eq 5 beta and temperature factors of audit B2 for series 1-3") {
  struct Row { int series; double beta_min, beta_s, f5, f35; };
  const Row rows[] = {{1, 2.7778e-3, 4.6296e-5, 0.3693, 2.4575},
                      {2, 2.3810e-3, 3.9683e-5, 0.4446, 2.0783},
                      {3, 2.0833e-3, 3.4722e-5, 0.3026, 2.9417}};
  for (const Row& r : rows) {
    const KineticParameters p = paper_series(r.series);
    const double E = *p.E_J_per_mol;
    CHECK(beta_per_min(E, p.t_i_min, 20.0) == Approx(r.beta_min).epsilon(1e-4));
    CHECK(beta_per_s(E, p.t_i_min, 20.0) == Approx(r.beta_s).epsilon(1e-4));
    CHECK(temperature_factor(E, 5.0) == Approx(r.f5).margin(1e-4));
    CHECK(temperature_factor(E, 35.0) == Approx(r.f35).margin(1e-4));
  }
}

TEST_CASE("activation report uses the given E and reports Eq 2 beside it, Eq 2 when E is absent") {
  KineticParameters p = paper_series(1);
  ActivationReport r = activation_report(p);
  CHECK(r.source == ActivationSource::given);
  CHECK(r.E_used_J_per_mol == 44977.0);
  REQUIRE(r.E_eq2_printed_J_per_mol.has_value());
  REQUIRE(r.eq2_relative_deviation.has_value());
  CHECK(*r.eq2_relative_deviation == Approx(0.0215).margin(5e-5));
  CHECK(r.beta_per_s == Approx(1.0 / (360.0 * 60.0)).epsilon(1e-14));

  p.E_J_per_mol.reset();
  r = activation_report(p);
  CHECK(r.source == ActivationSource::eq2_printed);
  CHECK(r.E_used_J_per_mol == Approx(45944.46).epsilon(1e-7));

  p.mix.reset();
  CHECK_THROWS_AS(activation_report(p), std::invalid_argument);
}

TEST_CASE("parameter validation names the key: N <= 0, T below freezing, paper-table T = 0, no E") {
  auto first_problem = [](KineticParameters p) {
    const auto v = parameter_problems(p);
    return v.empty() ? std::string() : v.front();
  };
  KineticParameters p = paper_series(1);
  CHECK(parameter_problems(p).empty());
  KineticParameters q = p;
  q.N = 0.0;
  CHECK(first_problem(q).rfind("N:", 0) == 0);
  q = p;
  q.T_C = -5.0;
  CHECK(first_problem(q).rfind("T_C:", 0) == 0);
  q = p;
  q.units = UnitReading::paper_table;
  q.T_C = 0.0;  // kT = k·0 °C: no Brownian motion and a division by zero in printed Eq 12
  CHECK(first_problem(q).rfind("T_C:", 0) == 0);
  q = p;
  q.N_d0 = 2.0 * q.N;
  CHECK(first_problem(q).rfind("N_d0:", 0) == 0);
  q = p;
  q.eta_Pa_s = -1.0;
  CHECK(first_problem(q).rfind("eta_Pa_s:", 0) == 0);
  q = p;
  q.E_J_per_mol.reset();
  q.mix.reset();
  CHECK(first_problem(q).rfind("E_J_per_mol:", 0) == 0);
  CHECK_THROWS_AS(derive_rates(q), std::invalid_argument);
}

TEST_CASE("Rates: Brownian time 0.1853 s (si) and 2.716 min (paper-table), beta independent of reading") {
  const Rates si = series_rates(1);
  const Rates table = series_rates(1, UnitReading::paper_table);
  CHECK(si.tau_B_s() == Approx(0.18530540).epsilon(1e-7));
  CHECK(table.tau_B_s() / 60.0 == Approx(2.716).margin(5e-4));
  CHECK(si.beta_per_s == table.beta_per_s);
  CHECK(si.kT_J == Approx(constants::k_B_J_per_K * 293.15).epsilon(1e-15));
  CHECK(table.kT_J == Approx(constants::k_B_J_per_K * 20.0).epsilon(1e-15));
  CHECK(si.c_per_s(10.0) == Approx(6.25e-4).epsilon(1e-14));
}
