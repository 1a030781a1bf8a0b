#include "kinetics/rates.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "kinetics/activation.hpp"
#include "kinetics/constants.hpp"
#include "kinetics/numerical_domain.hpp"

namespace thixodem::kinetics {

namespace {

// "%g" of x (messages only).
std::string g(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

// The rates without any check (derive_rates validates first).
Rates compute_rates(const KineticParameters& p) {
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

}  // namespace

std::vector<std::string> parameter_problems(const KineticParameters& p) {
  namespace dom = domain;
  std::vector<std::string> problems;
  auto need = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) problems.push_back(std::string(key) + ": " + what);
  };
  auto within = [](double x, double lo, double hi) { return std::isfinite(x) && x >= lo && x <= hi; };
  need(std::isfinite(p.N) && p.N > 0.0 && p.N <= dom::max_N_per_m3, "N",
       "must be a number concentration in (0, " + g(dom::max_N_per_m3) + "] m^-3");
  need(std::isfinite(p.N_d0) && p.N_d0 > 0.0 && p.N_d0 <= p.N, "N_d0",
       "must satisfy 0 < N_d0 <= N");
  need(within(p.eta_Pa_s, dom::min_eta_Pa_s, dom::max_eta_Pa_s), "eta_Pa_s",
       "must be a viscosity in [" + g(dom::min_eta_Pa_s) + ", " + g(dom::max_eta_Pa_s) + "] Pa·s");
  need(within(p.t_i_min, dom::min_t_i_min, dom::max_t_i_min), "t_i_min",
       "must be an initial setting time in [" + g(dom::min_t_i_min) + ", " + g(dom::max_t_i_min) +
           "] min");
  need(within(p.kappa, 0.0, dom::max_kappa), "kappa",
       "must be in [0, " + g(dom::max_kappa) + "] (lambda / A_cm)");
  need(within(p.cos_theta_cm0, dom::min_cos_theta_cm0, 1.0), "cos_theta_cm0",
       "must be a cosine in [" + g(dom::min_cos_theta_cm0) + ", 1]");
  if (p.units == UnitReading::paper_table)
    need(std::isfinite(p.T_C) && p.T_C > 0.0 && p.T_C < 100.0, "T_C",
         "must satisfy 0 < T_C < 100 °C in the paper-table reading (kT uses T in °C)");
  else
    need(std::isfinite(p.T_C) && p.T_C >= 0.0 && p.T_C < 100.0, "T_C",
         "must satisfy 0 <= T_C < 100 °C (liquid mixing water)");
  if (p.E_J_per_mol) {
    need(std::isfinite(*p.E_J_per_mol) && *p.E_J_per_mol > 0.0 &&
             *p.E_J_per_mol <= dom::max_E_J_per_mol,
         "E_J_per_mol", "must be an activation energy in (0, " + g(dom::max_E_J_per_mol) + "] J/mol");
  } else if (p.mix) {
    const double e = activation_energy_eq2(*p.mix);
    need(std::isfinite(e) && e > 0.0 && e <= dom::max_E_J_per_mol, "mix",
         "Eq 2 gives E = " + g(e) + " J/mol; expected an activation energy in (0, " +
             g(dom::max_E_J_per_mol) + "] J/mol");
  } else {
    problems.emplace_back("E_J_per_mol: missing (and no mix design to compute Eq 2)");
  }
  const struct {
    const char* key;
    double value;
  } stiffnesses[] = {{"k_n0_N_per_m", p.k_n0_N_per_m}, {"k_s0_N_per_m", p.k_s0_N_per_m},
                     {"dk_n_N_per_m", p.dk_n_N_per_m}, {"dk_s_N_per_m", p.dk_s_N_per_m}};
  for (const auto& k : stiffnesses)
    need(within(k.value, 0.0, dom::max_stiffness_N_per_m), k.key,
         "must be a stiffness in [0, " + g(dom::max_stiffness_N_per_m) + "] N/m");
  if (!problems.empty()) return problems;

  // The derived rates (numerical_domain.hpp), named by the key a user would change.
  const Rates r = compute_rates(p);
  need(r.aN_per_s <= dom::max_brownian_rate_per_s, "eta_Pa_s",
       "with N = " + g(p.N) + " m^-3, T_C = " + g(p.T_C) + " and eta_Pa_s = " + g(p.eta_Pa_s) +
           " the Brownian rate aN = 8 kT N/(3 eta) is " + g(r.aN_per_s) + " 1/s (tau_B = " +
           g(1.0 / r.aN_per_s) + " s), above the verified " + g(dom::max_brownian_rate_per_s) +
           " 1/s; raise eta_Pa_s or lower N");
  need(r.beta_per_s <= dom::max_hydration_rate_per_s, "t_i_min",
       "with t_i_min = " + g(p.t_i_min) + ", E = " + g(r.E_J_per_mol) + " J/mol and T_C = " +
           g(p.T_C) + " the hydration rate beta (Eq 5) is " + g(r.beta_per_s) +
           " 1/s, above the verified " + g(dom::max_hydration_rate_per_s) +
           " 1/s (saturation within a second); raise t_i_min");
  return problems;
}

Rates derive_rates(const KineticParameters& p) {
  if (const auto problems = parameter_problems(p); !problems.empty())
    throw std::invalid_argument(problems.front());
  return compute_rates(p);
}

}  // namespace thixodem::kinetics
