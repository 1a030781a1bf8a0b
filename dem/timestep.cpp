#include "dem/timestep.hpp"
#include "dem/message_format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace thixodem::dem {

double oscillator_critical_step(double k, double m, double zeta) {
  const double w0 = std::sqrt(k / m);
  return 2.0 / w0 * (std::sqrt(1.0 + zeta * zeta) - zeta);
}

namespace {
std::string g(double x) { return format_number(x, 4); }
}  // namespace

CriticalStep critical_time_step(const Particles& particles, const std::vector<LawForTimeStep>& laws) {
  CriticalStep out;
  out.dt_s = std::numeric_limits<double>::infinity();
  // the two lightest particles
  double m1 = std::numeric_limits<double>::infinity(), m2 = m1;
  double r1 = 0.0, r2 = 0.0;  // their radii
  for (std::size_t i = 0; i < particles.mass.size(); ++i) {
    const double m = particles.mass[i];
    if (m < m1) {
      m2 = m1;
      r2 = r1;
      m1 = m;
      r1 = particles.radius[i];
    } else if (m < m2) {
      m2 = m;
      r2 = particles.radius[i];
    }
  }
  if (!std::isfinite(m1)) return out;
  auto consider = [&](double dt, const std::string& what) {
    if (dt < out.dt_s) {
      out.dt_s = dt;
      out.limited_by = what;
    }
  };
  for (const auto& law : laws) {
    double m_eff;
    if (law.wall) {
      m_eff = m1;
    } else {
      if (!std::isfinite(m2)) continue;  // a single particle has no particle-particle contact
      m_eff = m1 * m2 / (m1 + m2);
    }
    const ContactParams& p = law.params;
    consider(oscillator_critical_step(p.k_n, m_eff, p.C_n),
             law.name + " normal: k_n = " + g(p.k_n) + " N/m, m* = " + g(m_eff) +
                 " kg, C_n = " + g(p.C_n));
    const double m_t = m_eff / 3.5;
    consider(oscillator_critical_step(p.k_s, m_t, p.C_s * std::sqrt(3.5)),
             law.name + " tangential (sliding + rolling): k_s = " + g(p.k_s) + " N/m, m_t = " +
                 g(m_t) + " kg, C_s = " + g(p.C_s));
    if (p.rolling_friction > 0.0) {
      // the rolling spring k_r = 2.25 k_n μ_r² R*² (dem/contact_law_rolling.hpp) on the
      // relative rotation of the two lightest spheres, I* = I_1 I_2/(I_1 + I_2), I = 2/5 m r²
      // (a wall: R* = r_1, I* = I_1); the rolling dashpot c_r = 2 η_r √(I_r k_r) with
      // I_r = 3.5 I* for solid spheres (I + m r² = 3.5 I) gives this mode the ratio η_r √3.5
      const double I1 = 0.4 * m1 * r1 * r1;
      double R_eff = r1, I_eff = I1;
      if (!law.wall) {
        const double I2 = 0.4 * m2 * r2 * r2;
        R_eff = r1 * r2 / (r1 + r2);
        I_eff = I1 * I2 / (I1 + I2);
      }
      const double k_r = 2.25 * p.k_n * p.rolling_friction * p.rolling_friction * R_eff * R_eff;
      consider(oscillator_critical_step(k_r, I_eff, p.rolling_damping * std::sqrt(3.5)),
               law.name + " rolling: k_r = " + g(k_r) + " N m/rad, I* = " + g(I_eff) +
                   " kg m2, rolling_friction = " + g(p.rolling_friction) +
                   ", rolling_damping = " + g(p.rolling_damping));
    }
  }
  return out;
}

}  // namespace thixodem::dem
