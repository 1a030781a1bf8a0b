#pragma once
// Inputs of the kinetics model (paper §2.2–2.3, Tables 2 and 4), in the units named by each
// field. The scenario reader (io/) fills these; the kinetics functions never parse anything.
// Conventions: ../docs/KINETICS.md and the physics audit (SI default; "paper-table" reading only
// as a documented switch, never mixed).
#include <optional>
#include <string>

namespace thixodem::kinetics {

// Which reading of the paper's units the formulas use (audit B3, convention 1).
//  si          : t in s, T in kelvin inside kT, eta in Pa·s, N as a number concentration (m^-3).
//  paper_table : t in min and T in °C inside kT — dimensionally wrong, kept only to reproduce
//                the paper's minute-scale trends; never mixed with si.
enum class UnitReading { si, paper_table };

// Mix design for Eq 2 (activation energy). All contents are mass FRACTIONS (0.09, not 9 %):
// fractions reproduce Table 2 to +2.15 % (audit B1, P12); percent is 12.9x off.
struct MixDesign {
  double P_C3A = 0.0;         // C3A content of the cement, mass fraction
  double P_C4AF = 0.0;        // C4AF content of the cement, mass fraction
  double B_m2_per_kg = 0.0;   // Blaine specific surface of the cement, m^2/kg
  double P_FA = 0.0;          // fly-ash replacement ratio, mass fraction
  double P_FA_CaO = 0.0;      // CaO content of the fly ash, mass fraction
  double P_slag = 0.0;        // slag replacement ratio, mass fraction
};

struct KineticParameters {
  std::string name;                    // e.g. "series 1 (OPC)"
  // Hydration (Eqs 1, 5, 13)
  std::optional<double> E_J_per_mol;   // activation energy as given (Table 2); used when present
  std::optional<MixDesign> mix;        // for Eq 2: computed and reported beside E
  double t_i_min = 0.0;                // initial setting time at 20 °C, min
  double T_C = 20.0;                   // environmental temperature, °C (Eqs 1/5 use 273+T as printed)
  // Brownian flocculation (Eq 3)
  double N = 5e17;                     // number of cementitious particles (concentration, m^-3)
  double N_d0 = 5e17;                  // dispersed count at the start of rest (= N right after mixing)
  double eta_Pa_s = 1e-3;              // viscosity of the mixing water, Pa·s
  // Shear deflocculation (Eqs 6–12): kappa = lambda / A_cm, both in the same length unit
  // (audit B4, convention 2), and cos(theta_cm0) (never given by the paper: 1 unless given).
  double kappa = 6.25e-5;
  double cos_theta_cm0 = 1.0;
  // Parallel-bond stiffness law (Eqs 16–17, Table 4), read as N/m (audit convention 5)
  double k_n0_N_per_m = 0.0;
  double k_s0_N_per_m = 0.0;
  double dk_n_N_per_m = 0.0;
  double dk_s_N_per_m = 0.0;
  UnitReading units = UnitReading::si;
};

}  // namespace thixodem::kinetics
