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
  for (double m : particles.mass) {
    if (m < m1) {
      m2 = m1;
      m1 = m;
    } else if (m < m2) {
      m2 = m;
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
  }
  return out;
}

}  // namespace thixodem::dem
