#include "kinetics/activation.hpp"

#include <cmath>
#include <stdexcept>

#include "kinetics/constants.hpp"

namespace thixodem::kinetics {

namespace {
// The cement part of Eq 2, common to both readings of the admixture factor.
double eq2_cement_part(const MixDesign& m) {
  return 22100.0 * std::pow(m.P_C3A, 0.30) * std::pow(m.P_C4AF, 0.25) * std::pow(m.B_m2_per_kg, 0.35);
}
}  // namespace

double activation_energy_eq2(const MixDesign& m) {
  // As printed: (1 − 1.05 · P_FA · P_FA-CaO / 0.40 + 0.40 · P_slag).
  return eq2_cement_part(m) * (1.0 - 1.05 * m.P_FA * m.P_FA_CaO / 0.40 + 0.40 * m.P_slag);
}

double activation_energy_eq2_schindler_folliard(const MixDesign& m) {
  // Schindler & Folliard (2005): (1 − 1.05 · P_FA · (1 − P_FA-CaO / 0.40) + 0.40 · P_slag).
  return eq2_cement_part(m) * (1.0 - 1.05 * m.P_FA * (1.0 - m.P_FA_CaO / 0.40) + 0.40 * m.P_slag);
}

double temperature_factor(double E_J_per_mol, double T_C) {
  using namespace constants;
  return std::exp(E_J_per_mol / R_J_per_mol_K *
                  (1.0 / eq1_reference_K - 1.0 / (eq1_celsius_offset + T_C)));
}

double beta_per_min(double E_J_per_mol, double t_i_min, double T_C) {
  return temperature_factor(E_J_per_mol, T_C) / t_i_min;
}

double beta_per_s(double E_J_per_mol, double t_i_min, double T_C) {
  return beta_per_min(E_J_per_mol, t_i_min, T_C) / constants::seconds_per_minute;
}

ActivationReport activation_report(const KineticParameters& p) {
  ActivationReport r;
  r.E_given_J_per_mol = p.E_J_per_mol;
  if (p.mix) {
    r.E_eq2_printed_J_per_mol = activation_energy_eq2(*p.mix);
    r.E_eq2_sf_J_per_mol = activation_energy_eq2_schindler_folliard(*p.mix);
  }
  if (p.E_J_per_mol) {
    r.E_used_J_per_mol = *p.E_J_per_mol;
    r.source = ActivationSource::given;
    if (r.E_eq2_printed_J_per_mol)
      r.eq2_relative_deviation = (*r.E_eq2_printed_J_per_mol - *p.E_J_per_mol) / *p.E_J_per_mol;
  } else if (r.E_eq2_printed_J_per_mol) {
    r.E_used_J_per_mol = *r.E_eq2_printed_J_per_mol;
    r.source = ActivationSource::eq2_printed;
  } else {
    throw std::invalid_argument("E_J_per_mol: no activation energy given and no mix design for Eq 2");
  }
  r.temperature_factor = temperature_factor(r.E_used_J_per_mol, p.T_C);
  r.beta_per_min = r.temperature_factor / p.t_i_min;
  r.beta_per_s = r.beta_per_min / constants::seconds_per_minute;
  return r;
}

double activation_energy_used(const KineticParameters& p) {
  return activation_report(p).E_used_J_per_mol;
}

}  // namespace thixodem::kinetics
