#pragma once
// Parameters of the paper's viscous damping contact (its Fig. 1(a); Table 3 for the springs and
// the friction, Table 4 for C_n, C_s), one set for particle–particle pairs and one for
// particle–wall pairs (a wall set may carry its own).
//
// Units and readings (audit convention 5, docs/DEM.md "Modelling choices"):
//  * k_n, k_s are point stiffnesses in N/m (force per displacement). The paper's header says
//    N/m³; read literally the springs would be 10⁶× too soft to hold a particle up (audit §C).
//  * C_n, C_s are fractions of critical damping (dimensionless): the dashpot of a contact is
//    c = 2 C √(m* k) with m* = m_i m_j/(m_i + m_j) (m* = m for a wall). With this reading a
//    contact has the same restitution whatever the masses; read as N·s/m the damping ratio
//    would vary from 0.02 to 6 between series and contact types (audit §C).
//  * friction is the Coulomb coefficient (f^p for particles, f^w for walls).
//  * rolling_friction μ_r (dimensionless) is not in the paper: the elastic–plastic rolling
//    resistance of dem/contact_law_rolling.hpp (0 = none, the paper's contact). The rolling
//    moment of a contact is capped at μ_r R* f_n, R* = r_i r_j/(r_i + r_j) (r_i for a wall).
//    rolling_damping η_r is its dashpot as a fraction of critical damping (default 0.3, the
//    value Ai et al. 2011 use; it acts only while rolling_friction > 0).
#include <cmath>
#include <string>

namespace thixodem::dem {

struct ContactParams {
  double k_n = 0.0;       // normal spring, N/m
  double k_s = 0.0;       // tangential spring, N/m
  double C_n = 0.0;       // normal dashpot, fraction of critical damping
  double C_s = 0.0;       // tangential dashpot, fraction of critical damping
  double friction = 0.0;  // Coulomb coefficient
  double rolling_friction = 0.0;  // μ_r, rolling resistance (dem/contact_law_rolling.hpp)
  double rolling_damping = 0.3;   // η_r, its dashpot as a fraction of critical (Ai et al. 2011)

  bool operator==(const ContactParams&) const = default;
};

// Throws SetupError naming `which` ("particle-particle contact", "wall 'beaker'") when a
// stiffness is not > 0, a damping fraction is negative or ≥ 1 (an over-damped contact never
// rebounds; the explicit scheme's limit below is derived for 0 ≤ C < 1), or the friction is
// negative, or the rolling friction is negative, or anything is not finite.
void check_contact_params(const ContactParams& p, const std::string& which);

// Restitution of the linear spring–dashpot contact for damping fraction ζ < 1, counted when the
// total normal force returns to zero (the engine's no-tension law, dem/contact_law_viscous.hpp):
//   e = exp(−ζ (π − φ)/√(1−ζ²)),  φ = atan2(2ζ√(1−ζ²), 1 − 2ζ²).
// For ζ ≤ 1/√2. (The textbook e = exp(−πζ/√(1−ζ²)) counts until the overlap returns to zero
// and lets the dashpot pull the spheres together at the end; see docs/DEM.md.)
double restitution_no_tension(double zeta);
// Duration of that contact: (π − φ)/ω_d, ω_d = √(k/m*)·√(1−ζ²).
double contact_duration_no_tension(double k, double m_eff, double zeta);
// Textbook forms (overlap-based end of contact): e = exp(−πζ/√(1−ζ²)), t_c = π/ω_d.
double restitution_overlap_based(double zeta);
// Inverse of restitution_overlap_based (ζ from e), the usual "C_n from a target e".
double damping_for_restitution_overlap_based(double e);

}  // namespace thixodem::dem
