#pragma once
// The model's rate constants in FRACTIONS x = N_•/N and per SECOND, derived once from
// KineticParameters for the selected unit reading. Every closed form and both ODE integrators
// take a Rates; they never look at UnitReading again, so the two readings cannot be mixed.
//
//   beta      Eq 5 hydration rate, 1/s (= f(T)/(60 t_i)); same in both readings (β t is
//             dimensionless whenever t and t_i share a unit).
//   aN        Brownian flocculation rate in fractions: dx_d/dt = −aN x_d² with
//             a = 8kT/(3η) (Eq 3 with its time factor, audit A1), so tau_B = 1/(aN).
//               si          : kT = k_B (T_C + 273.15), t in s  → aN = 8 k_B T_K N / (3η)  [1/s]
//               paper_table : kT = k_B T_C, t in min           → aN = 8 k_B T_C N / (3η) / 60
//             (series 1: tau_B = 0.1853 s (si) or 2.716 min (paper_table), audit B3).
//   x_d0      N_d0 / N (dispersed fraction at the start of the first rest; 1 after mixing).
//   c(γ̇)      shear deflocculation rate c = κ γ̇ / cos θ_cm0, 1/s (convention 2, Eqs 10–12);
//             γ̇ is always a physical shear rate in 1/s.
// The raw dimensional quantities are kept as well, because the printed Eq 12 (audit A2) keeps a
// logarithm of a dimensional quantity and must be evaluated in the reading's own units.
#include <string>
#include <vector>

#include "kinetics/parameters.hpp"

namespace thixodem::kinetics {

struct Rates {
  double beta_per_s = 0.0;
  double aN_per_s = 0.0;
  double x_d0 = 1.0;
  double kappa_over_cos = 0.0;   // κ / cos θ_cm0
  // Raw quantities in the reading's units (for the printed forms only).
  UnitReading units = UnitReading::si;
  double N = 0.0;                // as given (m^-3)
  double N_d0 = 0.0;
  double eta_Pa_s = 0.0;
  double kT_J = 0.0;             // k_B·T_K (si) or k_B·T_C (paper_table)
  double time_unit_s = 1.0;      // 1 (si) or 60 (paper_table): t_reading = t_s / time_unit_s
  double E_J_per_mol = 0.0;      // the E used (activation_report)
  double temperature_factor = 1.0;

  double c_per_s(double shear_rate_per_s) const { return kappa_over_cos * shear_rate_per_s; }
  double tau_B_s() const { return 1.0 / aN_per_s; }
};

// Every problem with p as "key: problem" (key names as in KineticParameters / the scenario
// format: N, N_d0, eta_Pa_s, T_C, t_i_min, E_J_per_mol, kappa, cos_theta_cm0, ...). Empty when
// valid. Rules (limits in numerical_domain.hpp): 0 < N ≤ 1e30, 0 < N_d0 ≤ N,
// 1e-6 ≤ eta ≤ 1e3, 1e-2 ≤ t_i ≤ 1e6 min, 0 ≤ kappa ≤ 100, 1e-3 ≤ cos θ_cm0 ≤ 1,
// 0 ≤ T_C < 100 (si) and 0 < T_C < 100 (paper_table: kT = k·T_C must be > 0, audit D6),
// E given or from a mix design's Eq 2 in (0, 2e5] J/mol, stiffnesses in [0, 1e12] N/m, all
// finite; then the derived rates aN ≤ 1e3 1/s (named eta_Pa_s) and β ≤ 1 1/s (named t_i_min).
std::vector<std::string> parameter_problems(const KineticParameters& p);

// Throws std::invalid_argument (message = first problem) when parameter_problems is non-empty.
Rates derive_rates(const KineticParameters& p);

}  // namespace thixodem::kinetics
