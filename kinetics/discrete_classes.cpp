#include "kinetics/discrete_classes.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

namespace thixodem::kinetics {

double x_da_eq14(double x_ha, double x_fa) { return 1.0 - x_ha - x_fa; }

DiscreteCounts discrete_counts_eq15(long N_star, double x_h, double x_f, double x_d) {
  if (N_star < 0) throw std::invalid_argument("N_star: must be >= 0");
  const std::array<double, 3> x{x_h, x_f, x_d};
  double sum = 0.0;
  for (const double v : x) {
    if (!(std::isfinite(v) && v >= 0.0))
      throw std::invalid_argument("discrete_counts_eq15: fractions must be finite and >= 0");
    sum += v;
  }
  if (!(sum > 0.0)) throw std::invalid_argument("discrete_counts_eq15: fractions sum to 0");
  // Eq 15: N*·x / Σx, floored; the remaining units go to the largest remainders.
  std::array<long, 3> n{};
  std::array<double, 3> rem{};
  long assigned = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const double exact = static_cast<double>(N_star) * x[i] / sum;
    n[i] = static_cast<long>(std::floor(exact));
    rem[i] = exact - static_cast<double>(n[i]);
    assigned += n[i];
  }
  for (long left = N_star - assigned; left > 0; --left) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < 3; ++i)
      if (rem[i] > rem[best]) best = i;  // strict: ties go to the class listed first
    ++n[best];
    rem[best] = -1.0;  // each class receives at most one extra unit
  }
  return DiscreteCounts{n[0], n[1], n[2]};
}

}  // namespace thixodem::kinetics
