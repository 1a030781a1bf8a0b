#pragma once
// Physical constants and the paper's printed temperature constants (Eqs 1, 3, 5).
// Why two Celsius offsets: Eqs 1/5 are evaluated exactly as printed (293 and 273 + T, so that
// the temperature factor is exactly 1 at 20 °C, audit B2), while kT inside the Brownian rate
// (Eq 3) uses the thermodynamic temperature T_C + 273.15 K (audit convention 1).
namespace thixodem::kinetics::constants {

inline constexpr double k_B_J_per_K = 1.380649e-23;  // Boltzmann constant (exact, SI 2019)
inline constexpr double R_J_per_mol_K = 8.3144;      // gas constant as printed below Eq 1
inline constexpr double eq1_reference_K = 293.0;     // "1/293" in Eqs 1, 5, 13 as printed
inline constexpr double eq1_celsius_offset = 273.0;  // "273 + T" in Eqs 1, 5, 13 as printed
inline constexpr double kelvin_offset = 273.15;      // T_K = T_C + 273.15 inside kT (Eq 3)
inline constexpr double seconds_per_minute = 60.0;

}  // namespace thixodem::kinetics::constants
