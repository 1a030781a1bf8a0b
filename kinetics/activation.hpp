#pragma once
// Hydration kinetics inputs: activation energy (Eq 2) and the hydration rate beta (Eq 5).
//
// Eq 2 as printed:  E = 22100 · P_C3A^0.30 · P_C4AF^0.25 · B^0.35
//                          · (1 − 1.05 · P_FA · P_FA-CaO / 0.40 + 0.40 · P_slag)
// with mass FRACTIONS (0.09) and B in m²/kg: gives 45 944.46 J/mol for series 1, +2.15 % above
// Table 2's 44 977 (audit B1, P12). The printed fly-ash term needs an implausible 35.5 % CaO to
// reproduce Table 2 for series 2; the Schindler–Folliard form, of which Eq 2 is evidently a
// transcription, f = 1 − 1.05 · P_FA · (1 − P_FA-CaO/0.40) + 0.40 · P_slag, needs 4.5 % CaO.
// Both are offered; neither replaces a given E (audit convention 3).
#include <optional>

#include "kinetics/parameters.hpp"

namespace thixodem::kinetics {

// Eq 2 exactly as printed (fly-ash factor P_FA · P_FA-CaO / 0.40), J/mol.
double activation_energy_eq2(const MixDesign& mix);
// Eq 2 with the Schindler–Folliard fly-ash factor P_FA · (1 − P_FA-CaO / 0.40), J/mol.
double activation_energy_eq2_schindler_folliard(const MixDesign& mix);

// Temperature factor of Eqs 1/5/13 as printed: f(T) = exp[E/R · (1/293 − 1/(273 + T_C))];
// f(20 °C) = 1 exactly.
double temperature_factor(double E_J_per_mol, double T_C);
// Eq 5: beta = f(T) / t_i, per minute (t_i in min) and per second.
double beta_per_min(double E_J_per_mol, double t_i_min, double T_C);
double beta_per_s(double E_J_per_mol, double t_i_min, double T_C);

// Which E the model uses and why (given E wins; Eq 2 printed otherwise), with every variant
// beside it so that reports can show them.
enum class ActivationSource { given, eq2_printed };

struct ActivationReport {
  std::optional<double> E_given_J_per_mol;        // KineticParameters::E_J_per_mol
  std::optional<double> E_eq2_printed_J_per_mol;  // present when a MixDesign is given
  std::optional<double> E_eq2_sf_J_per_mol;       // Schindler–Folliard reading
  double E_used_J_per_mol = 0.0;
  ActivationSource source = ActivationSource::given;
  // (E_eq2_printed − E_given) / E_given when both exist (series 1: +0.0215)
  std::optional<double> eq2_relative_deviation;
  double temperature_factor = 1.0;  // f(T_C) with E_used
  double beta_per_min = 0.0;        // Eq 5 with E_used
  double beta_per_s = 0.0;
};

// Throws std::invalid_argument when neither E nor a mix design is given.
ActivationReport activation_report(const KineticParameters& p);
double activation_energy_used(const KineticParameters& p);

}  // namespace thixodem::kinetics
