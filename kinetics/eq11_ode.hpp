#pragma once
// Eq 11 integrated as an ODE by CVODE (BDF, dense, analytic 1x1 Jacobian = 0):
//   d x_fa/dt* = −c · x_f^rest(t0 + t*),   x_fa(0) = x_f^rest(t0)  (raw, unclamped)
// An independent numerical check of the exact closed form of Eq 12 (verify_eq12.hpp).
#include <span>
#include <vector>

#include "kinetics/rates.hpp"

namespace thixodem::kinetics {

struct Eq11OdeResult {
  std::vector<double> x_fa_raw;  // at each requested t* (same order; t* must be ascending, ≥ 0)
  long steps = 0;
  long rhs_evals = 0;
};

Eq11OdeResult eq11_cvode(const Rates& r, double t0_s, double shear_rate_per_s,
                         std::span<const double> tstar_s, double rtol = 1e-13,
                         double atol = 1e-16);

}  // namespace thixodem::kinetics
