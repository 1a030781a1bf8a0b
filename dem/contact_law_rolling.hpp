#pragma once
// Rolling resistance of a contact: the elastic–plastic spring–dashpot of Iwashita & Oda (1998)
// in the form of Ai, Chen, Rotter & Ooi (2011), their "type C" (the model LIGGGHTS calls
// `rolling_friction epsd`). Not in the paper: its spheres have no rolling resistance, and
// without one a sphere on a flat frictional table rolls on forever (docs/DEM.md "Rolling
// resistance" gives the reasons for the model and the checks).
//
// Conventions as dem/contact_law_viscous.hpp (n unit from i to j; for a wall contact i is the
// particle here, j the wall). w_rel = ω_i − ω_j; only its rolling part, perpendicular to n,
// loads the spring (twisting about n is left free, as in Ai et al.).
//
//   rolling rate  w_r = w_rel − (w_rel·n) n
//   spring        M_k ← M_k rotated into the current tangent plane (keeping |M_k|),
//                 M_k ← M_k − k_r w_r Δt,    k_r = 2.25 k_n μ_r² R*²   (N·m/rad)
//   limit         |M_k| ≤ μ_r R* f_n: beyond it M_k is rescaled onto the limit (full mobilisation)
//   dashpot       M_d = −c_r w_r while the spring is below the limit, 0 at the limit (Ai et al.:
//                 the moment never exceeds the limit while rolling plastically),
//                 c_r = 2 η_r √(I_r k_r),  1/I_r = 1/(I_i + m_i r_i²) + 1/(I_j + m_j r_j²)
//                 (a wall: I_r = I_i + m_i r_i²; the rocking of a sphere about its contact)
//   moments       +(M_k + M_d) on i, −(M_k + M_d) on j
//   R* = r_i r_j/(r_i + r_j) (a wall: r_i).
//
// Why the dashpot: a sphere at rest on its spring rocks about the contact point, a motion in
// which the contact point does not slide, so neither the normal nor the tangential dashpot damps
// it; without M_d it rocks for ever (tests/dem: a sphere rolled to rest on a plane).
// The spring's energy is ½|M_k|²/k_r (World::energies counts it with the contact springs); the
// cap only shortens M_k and the dashpot only dissipates. A contact that starts
// (touching_before false) starts with M_k = 0, as the tangential spring does.
#include <cmath>

#include "dem/contact_law_viscous.hpp"

namespace thixodem::dem {

// One evaluation for a touching contact with rolling resistance (c.mu_r > 0). n unit,
// (wx, wy, wz) = ω_i − ω_j, R_eff = R*, I_r as above, f_n >= 0 the contact's normal force,
// M the contact's stored spring moment on i (3 doubles, updated). The moment on i, spring plus
// dashpot, is written to (mx, my, mz).
inline void rolling_resistance(double nx, double ny, double nz, double wx, double wy, double wz,
                               double R_eff, double I_r, double f_n, const ViscousCoefficients& c,
                               double dt, bool touching_before, double* M, double& mx, double& my,
                               double& mz) {
  const double s = wx * nx + wy * ny + wz * nz;
  const double rx = wx - s * nx, ry = wy - s * ny, rz = wz - s * nz;
  if (touching_before) {
    rotate_spring_into_plane(M, nx, ny, nz);
  } else {
    M[0] = M[1] = M[2] = 0.0;
  }
  const double k_r_dt = c.k_r_per_R2 * R_eff * R_eff * dt;
  M[0] -= k_r_dt * rx;
  M[1] -= k_r_dt * ry;
  M[2] -= k_r_dt * rz;
  const double limit = c.mu_r * R_eff * f_n;
  const double m2 = M[0] * M[0] + M[1] * M[1] + M[2] * M[2];
  if (m2 > limit * limit) {  // full mobilisation: plastic rolling, no dashpot
    const double f = limit / std::sqrt(m2);
    M[0] *= f;
    M[1] *= f;
    M[2] *= f;
    mx = M[0];
    my = M[1];
    mz = M[2];
    return;
  }
  const double c_r = c.damp_r * R_eff * std::sqrt(I_r);
  mx = M[0] - c_r * rx;
  my = M[1] - c_r * ry;
  mz = M[2] - c_r * rz;
}

// I_r of the rolling dashpot for two spheres of masses m_i, m_j and radii r_i, r_j (solid:
// I + m r² = 1.4 m r²); for a wall pass m_j = 0.
inline double rolling_inertia(double m_i, double r_i, double m_j, double r_j) {
  const double a = 1.4 * m_i * r_i * r_i;
  if (m_j == 0.0) return a;
  const double b = 1.4 * m_j * r_j * r_j;
  return a * b / (a + b);
}

// Energy held by the rolling spring of a contact: ½ |M_k|²/k_r, J (0 without rolling resistance).
inline double rolling_elastic_energy(const ViscousCoefficients& c, double R_eff, const Vec3& M) {
  const double k_r = c.k_r_per_R2 * R_eff * R_eff;
  return k_r > 0.0 ? 0.5 * M.squaredNorm() / k_r : 0.0;
}

}  // namespace thixodem::dem
