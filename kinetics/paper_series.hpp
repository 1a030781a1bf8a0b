#pragma once
// The three mortars of the paper (Tables 2 and 4, §3.1) as built-in parameter sets.
//   series 1: OPC only;  series 2: 20 % JIS Type II fly ash;  series 3: 50 % slag (JIS 8000).
// Blank Table 2 cells for series 2/3 are read as merged cells holding the series 1 value
// (T, P_C3A, P_C4AF, B, N, η, λ). κ = λ/A_cm with both in the same unit (audit B4):
// 5e-16/8.0e-12 = 6.25e-5, 5e-16/7.5e-12 = 6.667e-5, 5e-16/10.0e-12 = 5e-5.
// The sources of every value are in paper_series.cpp (table, section, or "assumed: why").
// scenes/paper/series{1,2,3}.toml hold the same values (a test compares them).
#include "kinetics/parameters.hpp"

namespace thixodem::kinetics {

// series ∈ {1, 2, 3}, otherwise std::invalid_argument. units = si.
KineticParameters paper_series(int series);

// Table 2 as printed (merged cells filled), for provenance and reports.
struct PaperTable2Row {
  int series = 0;
  double E_J_per_mol = 0.0;
  double t_i_min = 0.0;
  double A_cm_1e_12_mm = 0.0;     // "A_cm (mm, ×10^-12)"
  double rest_interval_min = 0.0; // Δt: interval between viscometer tests (not a kinetic input)
  double T_C = 0.0;
  double P_C3A_percent = 0.0;
  double P_C4AF_percent = 0.0;
  double B_m2_per_kg = 0.0;
  double N = 0.0;
  double eta_Pa_s = 0.0;
  double lambda = 0.0;
};
PaperTable2Row paper_table2(int series);

}  // namespace thixodem::kinetics
