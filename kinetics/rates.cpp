#include "kinetics/rates.hpp"

#include <cmath>
#include <stdexcept>

#include "kinetics/activation.hpp"
#include "kinetics/constants.hpp"

namespace thixodem::kinetics {

std::vector<std::string> parameter_problems(const KineticParameters& p) {
  std::vector<std::string> problems;
  auto need = [&](bool ok, const char* key, const char* what) {
    if (!ok) problems.push_back(std::string(key) + ": " + what);
  };
  need(std::isfinite(p.N) && p.N > 0.0, "N", "must be a finite number > 0");
  need(std::isfinite(p.N_d0) && p.N_d0 > 0.0 && p.N_d0 <= p.N, "N_d0",
       "must satisfy 0 < N_d0 <= N");
  need(std::isfinite(p.eta_Pa_s) && p.eta_Pa_s > 0.0, "eta_Pa_s", "must be > 0 (Pa·s)");
  need(std::isfinite(p.t_i_min) && p.t_i_min > 0.0, "t_i_min", "must be > 0 (min)");
  need(std::isfinite(p.kappa) && p.kappa >= 0.0, "kappa", "must be >= 0 (lambda / A_cm)");
  need(std::isfinite(p.cos_theta_cm0) && p.cos_theta_cm0 > 0.0 && p.cos_theta_cm0 <= 1.0,
       "cos_theta_cm0", "must satisfy 0 < cos(theta_cm0) <= 1");
  if (p.units == UnitReading::paper_table)
    need(std::isfinite(p.T_C) && p.T_C > 0.0 && p.T_C < 100.0, "T_C",
         "must satisfy 0 < T_C < 100 °C in the paper-table reading (kT uses T in °C)");
  else
    need(std::isfinite(p.T_C) && p.T_C >= 0.0 && p.T_C < 100.0, "T_C",
         "must satisfy 0 <= T_C < 100 °C (liquid mixing water)");
  if (p.E_J_per_mol) {
    need(std::isfinite(*p.E_J_per_mol) && *p.E_J_per_mol > 0.0, "E_J_per_mol", "must be > 0 (J/mol)");
  } else if (p.mix) {
    const double e = activation_energy_eq2(*p.mix);
    need(std::isfinite(e) && e > 0.0, "mix", "Eq 2 gives no positive activation energy");
  } else {
    problems.emplace_back("E_J_per_mol: missing (and no mix design to compute Eq 2)");
  }
  for (const double k : {p.k_n0_N_per_m, p.k_s0_N_per_m, p.dk_n_N_per_m, p.dk_s_N_per_m})
    if (!std::isfinite(k) || k < 0.0) {
      problems.emplace_back("k_n0/k_s0/dk_n/dk_s: stiffnesses must be finite and >= 0 (N/m)");
      break;
    }
  return problems;
}

Rates derive_rates(const KineticParameters& p) {
  if (const auto problems = parameter_problems(p); !problems.empty())
    throw std::invalid_argument(problems.front());
  using namespace constants;
  const ActivationReport act = activation_report(p);
  Rates r;
  r.units = p.units;
  r.N = p.N;
  r.N_d0 = p.N_d0;
  r.eta_Pa_s = p.eta_Pa_s;
  r.x_d0 = p.N_d0 / p.N;
  r.E_J_per_mol = act.E_used_J_per_mol;
  r.temperature_factor = act.temperature_factor;
  r.beta_per_s = act.beta_per_s;
  r.kappa_over_cos = p.kappa / p.cos_theta_cm0;
  if (p.units == UnitReading::si) {
    r.kT_J = k_B_J_per_K * (p.T_C + kelvin_offset);
    r.time_unit_s = 1.0;
  } else {
    r.kT_J = k_B_J_per_K * p.T_C;  // the dimensionally wrong reading of audit B3
    r.time_unit_s = seconds_per_minute;
  }
  // a N = 8 kT N / (3 η) per reading time unit, converted to 1/s.
  r.aN_per_s = 8.0 * r.kT_J * p.N / (3.0 * p.eta_Pa_s) / r.time_unit_s;
  return r;
}

}  // namespace thixodem::kinetics
