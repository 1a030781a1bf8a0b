#include "kinetics/population_rhs.hpp"

#include <cmath>

namespace thixodem::kinetics {

double shear_c_per_s(const PopulationRhsData& d, double t_s) {
  if (d.segment == nullptr) return 0.0;
  if (d.shear_constant) return d.c_constant_per_s;
  return d.kappa_over_cos * d.segment->shear_rate_at(t_s - d.segment_start_s);
}

void set_segment(PopulationRhsData& d, const Segment* g, double t_start_s) {
  d.segment = g;
  d.segment_start_s = t_start_s;
  d.shear_constant = g != nullptr && !g->shear_rate_of_time &&
                     g->shear_rate_start_per_s == g->shear_rate_end_per_s;
  d.c_constant_per_s = d.shear_constant ? d.kappa_over_cos * g->shear_rate_start_per_s : 0.0;
}

namespace {

enum : int { H_ = 0, D_ = 1, F_ = 2, I_ = 3 };  // state indices

// Everything the RHS and the Jacobian share.
struct Parts {
  double s_d, s_f, s_i;   // 1 where the pool is > 0 (the branch of x⁺), else 0
  double d, f, i;         // x_d⁺, x_f⁺, x_i⁺
  double delta;           // draw weight of the dispersed pools
  double ddelta_df;       // ∂δ/∂x_f
  double w_f, w_d, w_i;   // hydration draw weights
  double W, F;            // Σw, free material
  double H, dH_dF;        // total hydration rate and its slope
};

// exp(−a) for a ≥ 0, with the underflow (a > 745: exp(−a) rounds to +0) taken without calling
// exp: glibc's underflow path is slow, and x_f/ε_f ≈ 1e6 is the common case. Bit-identical.
inline double exp_neg(double a) { return a > 745.5 ? 0.0 : std::exp(-a); }

Parts parts(const PopulationRhsData& dat, const double* y) {
  Parts p{};
  p.s_d = y[D_] > 0.0 ? 1.0 : 0.0;
  p.s_f = y[F_] > 0.0 ? 1.0 : 0.0;
  p.s_i = y[I_] > 0.0 ? 1.0 : 0.0;
  p.d = p.s_d * y[D_];
  p.f = p.s_f * y[F_];
  p.i = p.s_i * y[I_];
  if (dat.proportional_draw) {
    p.delta = 1.0;
    p.ddelta_df = 0.0;
  } else {
    p.delta = exp_neg(p.f / dat.floc_switch_scale);
    p.ddelta_df = -p.s_f * p.delta / dat.floc_switch_scale;
  }
  p.w_f = p.f;
  p.w_d = p.delta * p.d;
  p.w_i = p.delta * p.i;
  p.W = p.w_f + p.w_d + p.w_i;
  p.F = p.f + p.d + p.i;
  const double e = exp_neg(p.F / dat.saturation_scale);
  p.H = dat.beta_per_s * (1.0 - e);
  p.dH_dF = dat.beta_per_s * e / dat.saturation_scale;
  return p;
}

}  // namespace

void population_rhs(const PopulationRhsData& d, double t_s, const double* y, double* ydot) {
  const Parts p = parts(d, y);
  const double c = shear_c_per_s(d, t_s);
  const double r = d.reflocculate ? 1.0 : 0.0;
  const double h_f = p.W > 0.0 ? p.H * p.w_f / p.W : 0.0;
  const double h_d = p.W > 0.0 ? p.H * p.w_d / p.W : 0.0;
  const double h_i = p.W > 0.0 ? p.H * p.w_i / p.W : 0.0;
  const double brownian = d.aN_per_s * y[D_] * std::fabs(y[D_]);  // perikinetic, Eq 3
  const double shear = c * p.f;                                    // Eqs 8–10: ∝ N_f
  ydot[H_] = h_f + h_d + h_i;
  ydot[D_] = -brownian + r * shear - h_d;
  ydot[F_] = brownian - shear - h_f;
  ydot[I_] = (1.0 - r) * shear - h_i;
}

void population_jacobian(const PopulationRhsData& d, double t_s, const double* y, double* J) {
  constexpr int n = population_dim;
  const Parts p = parts(d, y);
  const double c = shear_c_per_s(d, t_s);
  const double r = d.reflocculate ? 1.0 : 0.0;
  // Derivatives with respect to y_j = (x_h, x_d, x_f, x_i) on the branches taken.
  const double dw_f[n] = {0.0, 0.0, p.s_f, 0.0};
  const double dw_d[n] = {0.0, p.delta * p.s_d, p.d * p.ddelta_df, 0.0};
  const double dw_i[n] = {0.0, 0.0, p.i * p.ddelta_df, p.delta * p.s_i};
  const double dF[n] = {0.0, p.s_d, p.s_f, p.s_i};
  for (int j = 0; j < n; ++j) {
    double dh_f = 0.0, dh_d = 0.0, dh_i = 0.0;
    if (p.W > 0.0) {
      const double dH = p.dH_dF * dF[j];
      const double dW = dw_f[j] + dw_d[j] + dw_i[j];
      const double W2 = p.W * p.W;
      // ∂(H w/W) = ∂H · w/W + H (∂w · W − w · ∂W)/W²
      dh_f = dH * p.w_f / p.W + p.H * (dw_f[j] * p.W - p.w_f * dW) / W2;
      dh_d = dH * p.w_d / p.W + p.H * (dw_d[j] * p.W - p.w_d * dW) / W2;
      dh_i = dH * p.w_i / p.W + p.H * (dw_i[j] * p.W - p.w_i * dW) / W2;
    }
    const double dbrownian = (j == D_) ? 2.0 * d.aN_per_s * std::fabs(y[D_]) : 0.0;
    const double dshear = c * dw_f[j];
    J[H_ * n + j] = dh_f + dh_d + dh_i;
    J[D_ * n + j] = -dbrownian + r * dshear - dh_d;
    J[F_ * n + j] = dbrownian - dshear - dh_f;
    J[I_ * n + j] = (1.0 - r) * dshear - dh_i;
  }
}

}  // namespace thixodem::kinetics
