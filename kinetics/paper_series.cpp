#include "kinetics/paper_series.hpp"

#include <stdexcept>
#include <string>

namespace thixodem::kinetics {

PaperTable2Row paper_table2(int series) {
  // Table 2. Rows 2 and 3 print only E, t_i, A_cm (and Δt for row 3); the other cells are
  // blank and read as merged with row 1 (audit convention).
  PaperTable2Row r;
  r.series = series;
  r.rest_interval_min = 5.0;  // Table 2 Δt, row 1 (merged for row 2)
  r.T_C = 20.0;
  r.P_C3A_percent = 9.0;
  r.P_C4AF_percent = 9.0;
  r.B_m2_per_kg = 356.0;
  r.N = 5e17;
  r.eta_Pa_s = 0.001;
  r.lambda = 5e-16;
  switch (series) {
    case 1: r.E_J_per_mol = 44977.0; r.t_i_min = 360.0; r.A_cm_1e_12_mm = 8.0; break;
    case 2: r.E_J_per_mol = 36593.0; r.t_i_min = 420.0; r.A_cm_1e_12_mm = 7.5; break;
    case 3:
      r.E_J_per_mol = 53972.0; r.t_i_min = 480.0; r.A_cm_1e_12_mm = 10.0;
      r.rest_interval_min = 10.0;  // Table 2 Δt, row 3 (and §3.1: 10 min test interval)
      break;
    default: throw std::invalid_argument("series: must be 1, 2 or 3 (got " + std::to_string(series) + ")");
  }
  return r;
}

KineticParameters paper_series(int series) {
  const PaperTable2Row t = paper_table2(series);  // validates `series`
  KineticParameters p;
  p.units = UnitReading::si;                // audit convention 1
  p.E_J_per_mol = t.E_J_per_mol;            // Table 2 (used as given: convention 3)
  p.t_i_min = t.t_i_min;                    // Table 2
  p.T_C = t.T_C;                            // Table 2 (merged cell for S2/S3)
  p.N = t.N;                                // Table 2, read as a number concentration m^-3 (audit B3)
  p.N_d0 = t.N;                             // §2.2 below Eq 3: N_d0 ≈ N when rest starts right after mixing
  p.eta_Pa_s = t.eta_Pa_s;                  // Table 2
  // κ = λ / A_cm with λ (Table 2, 5e-16) and A_cm (Table 2, ×1e-12) in the same unit (audit B4).
  p.kappa = t.lambda / (t.A_cm_1e_12_mm * 1e-12);
  p.cos_theta_cm0 = 1.0;                    // assumed: never given by the paper (convention 2)
  MixDesign m;
  m.P_C3A = t.P_C3A_percent / 100.0;        // Table 2 "9 %" as a mass fraction (audit B1)
  m.P_C4AF = t.P_C4AF_percent / 100.0;      // Table 2
  m.B_m2_per_kg = t.B_m2_per_kg;            // Table 2: cement Blaine (E3/E1 = 1.2 needs it, audit B1)
  switch (series) {
    case 1:
      p.name = "series 1 (OPC)";            // §3.1
      p.k_n0_N_per_m = 1000.0; p.k_s0_N_per_m = 400.0;   // Table 4 row 1, read as N/m
      p.dk_n_N_per_m = 3966.0; p.dk_s_N_per_m = 1305.0;  // Table 4 row 1
      break;
    case 2:
      p.name = "series 2 (20 % fly ash)";   // §3.1: JIS Type II fly ash replaces 20 % of OPC
      m.P_FA = 0.20;                        // §3.1
      // assumed: CaO of the fly ash is not given (Ref. [14]); 4.5 % is typical of a low-calcium
      // JIS Type II ash and makes the Schindler–Folliard reading of Eq 2 reproduce Table 2's E
      // ratio (audit B1). Only used for the Eq 2 report; E is taken from Table 2.
      m.P_FA_CaO = 0.045;
      p.k_n0_N_per_m = 90.0; p.k_s0_N_per_m = 50.0;      // Table 4 row 2
      p.dk_n_N_per_m = 415.0; p.dk_s_N_per_m = 83.0;     // Table 4 row 2
      break;
    default:
      p.name = "series 3 (50 % slag)";      // §3.1: JIS 8000 GGBFS replaces 50 % of OPC
      m.P_slag = 0.50;                      // §3.1
      p.k_n0_N_per_m = 55.0; p.k_s0_N_per_m = 20.0;      // Table 4 row 3
      p.dk_n_N_per_m = 310.0; p.dk_s_N_per_m = 52.0;     // Table 4 row 3
      break;
  }
  p.mix = m;
  return p;
}

}  // namespace thixodem::kinetics
