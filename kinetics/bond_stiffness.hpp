#pragma once
// Eqs 16–17: parallel-bond stiffnesses of flocculated discrete particles at time t,
//   k_nt = x_fa · Δk_n + k_n0,   k_st = x_fa · Δk_s + k_s0,
// x_fa = N_fa/N from any of the closed forms or the ODE. Table 4 values, read as N/m (audit
// convention 5). Audit P10 (rest, t0 = 10 min): S1 (4854.61, 1668.35), S2 (494.99, 131.00),
// S3 (358.45, 70.90).
#include "kinetics/parameters.hpp"

namespace thixodem::kinetics {

struct BondStiffness {
  double k_nt_N_per_m = 0.0;
  double k_st_N_per_m = 0.0;
};

// x_fa outside [0, 1] → std::invalid_argument.
BondStiffness bond_stiffness_eq16_17(const KineticParameters& p, double x_fa);

}  // namespace thixodem::kinetics
