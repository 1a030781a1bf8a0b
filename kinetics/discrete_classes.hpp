#pragma once
// Eqs 14–15: the dispersed fraction in agitated state and the integer numbers of clumped,
// flocculated and dispersed DISCRETE particles among N* (the DEM's particles).
//
// Eq 15 multiplies each class by N*/N; the three real numbers must be turned into integers that
// sum to N* exactly: largest-remainder (Hamilton) rounding — floor each, then hand the missing
// units to the largest fractional parts; ties go to the class listed first (h, f, d).
// The fractions are normalised by their sum first (so rounding noise in the inputs cannot
// create or lose a particle). Audit B5/P11: series 1, t0 = 10 min, N* = 5903 → (164, 5737, 2).
// Note: §3.3 writes "N_h, N_fa, N_d"; the intended classes are N_ha, N_fa, N_da (audit B5).
namespace thixodem::kinetics {

// Eq 14 in fractions: x_da = 1 − x_ha − x_fa (negative inputs are the caller's bug: the clamped
// closed forms never produce them).
double x_da_eq14(double x_ha, double x_fa);

struct DiscreteCounts {
  long clumped = 0;       // N_ha^d
  long flocculated = 0;   // N_fa^d
  long dispersed = 0;     // N_da^d
};

// N_star ≥ 0, fractions ≥ 0 with a positive sum; otherwise std::invalid_argument.
DiscreteCounts discrete_counts_eq15(long N_star, double x_h, double x_f, double x_d);

}  // namespace thixodem::kinetics
