#include "kinetics/bond_stiffness.hpp"

#include <cmath>
#include <stdexcept>

namespace thixodem::kinetics {

BondStiffness bond_stiffness_eq16_17(const KineticParameters& p, double x_fa) {
  if (!(std::isfinite(x_fa) && x_fa >= 0.0 && x_fa <= 1.0))
    throw std::invalid_argument("x_fa: must be in [0, 1] (clamp the closed forms first)");
  return BondStiffness{x_fa * p.dk_n_N_per_m + p.k_n0_N_per_m,   // Eq 16
                       x_fa * p.dk_s_N_per_m + p.k_s0_N_per_m};  // Eq 17
}

}  // namespace thixodem::kinetics
