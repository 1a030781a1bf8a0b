#include "dem/contact_params.hpp"

#include <numbers>

#include "dem/errors.hpp"
#include "dem/message_format.hpp"

namespace thixodem::dem {
namespace {
std::string num(double x) { return format_number(x); }
}  // namespace

void check_contact_params(const ContactParams& p, const std::string& which) {
  auto bad = [&](const char* name, double value, const char* expected) {
    throw SetupError(which + ": " + name + " = " + num(value) + " is invalid; expected " +
                     expected);
  };
  if (!(std::isfinite(p.k_n) && p.k_n > 0.0)) bad("k_n", p.k_n, "a stiffness > 0 N/m");
  if (!(std::isfinite(p.k_s) && p.k_s > 0.0)) bad("k_s", p.k_s, "a stiffness > 0 N/m");
  if (!(std::isfinite(p.C_n) && p.C_n >= 0.0 && p.C_n < 1.0))
    bad("C_n", p.C_n, "a fraction of critical damping in [0, 1)");
  if (!(std::isfinite(p.C_s) && p.C_s >= 0.0 && p.C_s < 1.0))
    bad("C_s", p.C_s, "a fraction of critical damping in [0, 1)");
  if (!(std::isfinite(p.friction) && p.friction >= 0.0))
    bad("friction", p.friction, "a Coulomb coefficient >= 0");
  if (!(std::isfinite(p.rolling_friction) && p.rolling_friction >= 0.0))
    bad("rolling_friction", p.rolling_friction, "a rolling resistance coefficient >= 0");
  if (!(std::isfinite(p.rolling_damping) && p.rolling_damping >= 0.0 && p.rolling_damping < 1.0))
    bad("rolling_damping", p.rolling_damping, "a fraction of critical damping in [0, 1)");
}

namespace {
double phase(double zeta) {
  const double s = std::sqrt(1.0 - zeta * zeta);
  return std::atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta);
}
}  // namespace

// Overlap δ(t) = (v0/ω_d) e^{−ζω0 t} sin ω_d t. The normal force k δ + c δ' vanishes first at
// tan(ω_d t) = −2ζ√(1−ζ²)/(1−2ζ²), i.e. ω_d t = π − φ; the rebound speed is −δ'(t) there.
double restitution_no_tension(double zeta) {
  const double s = std::sqrt(1.0 - zeta * zeta);
  const double wt = std::numbers::pi - phase(zeta);
  // −δ'(t)/v0 = −e^{−ζ wt/s} (cos wt − (ζ/s) sin wt)
  return -std::exp(-zeta * wt / s) * (std::cos(wt) - zeta / s * std::sin(wt));
}

double contact_duration_no_tension(double k, double m_eff, double zeta) {
  const double wd = std::sqrt(k / m_eff) * std::sqrt(1.0 - zeta * zeta);
  return (std::numbers::pi - phase(zeta)) / wd;
}

double restitution_overlap_based(double zeta) {
  return std::exp(-std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));
}

double damping_for_restitution_overlap_based(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

}  // namespace thixodem::dem
