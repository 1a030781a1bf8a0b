#pragma once
// The paper's viscous damping contact (its Fig. 1(a)): linear normal and tangential springs,
// dashpots as fractions of critical damping, Coulomb slip, tangential spring history per
// contact. Header-only and allocation-free: the contact pass (dem/contact_pass.cpp) inlines it
// for every touching pair, the same code serves particle–particle and particle–wall contacts.
//
// Conventions (anchors §3.1): n is the unit normal from body i to body j (for a wall contact i is
// the wall and j the particle, n points from the wall's contact point to the particle centre);
// δ = overlap > 0; v_rel is the velocity of j's contact point relative to i's; the returned
// forces act on j (the force on i is the negative).
//
//   normal       f_n = max(0, k_n δ − c_n v_n),  v_n = v_rel·n,  c_n = 2 C_n √(m* k_n)
//   spring       ξ ← rotate ξ into the current tangent plane keeping |ξ|   (see below)
//                ξ ← ξ + v_t Δt,   v_t = v_rel − v_n n
//   tangential   F_t* = −k_s ξ − c_s v_t,  c_s = 2 C_s √(m* k_s)
//   slip         if |F_t*| > μ f_n:  F_t = μ f_n F_t*/|F_t*|  and  ξ ← −F_t/k_s
//
// Choices (docs/DEM.md gives the reasons at length):
//  * No tension: the total normal force is clamped at zero, so a dashpot never pulls two
//    separating spheres together at the end of a contact. The analytic restitution and
//    duration for this law are contact_params.hpp's *_no_tension functions.
//  * ξ is rotated rather than projected: projecting (ξ − (ξ·n)n) shrinks the stored spring
//    each time the contact plane turns, a silent loss of elastic energy that depends on the
//    time step; rescaling to the old length is the "rotated into the current tangent plane"
//    rule (first-order in the rotation, exact in length).
//  * On slip the spring is set to the Coulomb force alone (ξ = −F_t/k_s), not to
//    −(F_t + c_s v_t)/k_s, and capped at its trial length (the length before the reset): the
//    spring then never stores more elastic energy than the friction limit allows,
//    μ²f_n²/(2k_s), nor more than the displacement put into it, whatever the dashpots do.
#include <algorithm>
#include <cmath>
#include <limits>

#include "dem/contact_params.hpp"
#include "dem/vec3.hpp"

namespace thixodem::dem {

// Per-law constants with the mass-independent parts of the dashpots folded in:
// c_n = damp_n √m*, c_s = damp_s √m*.
struct ViscousCoefficients {
  double k_n = 0.0;
  double k_s = 0.0;
  double damp_n = 0.0;  // 2 C_n √k_n
  double damp_s = 0.0;  // 2 C_s √k_s
  double mu = 0.0;
  double inv_k_s = 0.0;
  // rolling resistance (dem/contact_law_rolling.hpp): μ_r, k_r/R*² = 2.25 k_n μ_r², and the
  // rolling dashpot's c_r/(R* √I_r) = 2 η_r √(2.25 k_n μ_r²)
  double mu_r = 0.0;
  double k_r_per_R2 = 0.0;
  double damp_r = 0.0;
};

inline ViscousCoefficients viscous_coefficients(const ContactParams& p) {
  ViscousCoefficients c;
  c.k_n = p.k_n;
  c.k_s = p.k_s;
  c.damp_n = 2.0 * p.C_n * std::sqrt(p.k_n);
  c.damp_s = 2.0 * p.C_s * std::sqrt(p.k_s);
  c.mu = p.friction;
  c.inv_k_s = p.k_s > 0.0 ? 1.0 / p.k_s : 0.0;
  c.mu_r = p.rolling_friction;
  c.k_r_per_R2 = 2.25 * p.k_n * p.rolling_friction * p.rolling_friction;
  c.damp_r = 2.0 * p.rolling_damping * std::sqrt(c.k_r_per_R2);
  return c;
}

struct ViscousForce {
  double f_n;  // normal force magnitude on j along +n, N (>= 0)
  Vec3 f_t;    // tangential force on j, N (⊥ n)
};

// Brings the stored spring ξ of a contact that was already touching into the tangent plane of
// the current normal n, keeping its length: project out ξ·n, then scale by
// f = |ξ|/|ξ_projected| = 1/√(1−u), u = (ξ·n)²/|ξ|². The normal turns little per step
// (u < 1e-6 means less than 1e-3 rad), where f = 1 + u/2 + 3u²/8 to 3e-19 — a division
// instead of a division and a square root on the critical path of every contact. The series
// is applied to every turn below 1e-3 rad, the tiniest too: skipping turns below 1e-6 rad (most
// contacts of a settled bed) saved the division but put a branch that goes either way at random
// in every contact, which cost more than it saved (bench/RESULTS.md, "Figures behind the code's
// design").
inline void rotate_spring_into_plane(double* xi, double nx, double ny, double nz) {
  const double len2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  const double s = xi[0] * nx + xi[1] * ny + xi[2] * nz;
  xi[0] -= s * nx;
  xi[1] -= s * ny;
  xi[2] -= s * nz;
  const double s2 = s * s;
  const double u = s2 / std::max(len2, std::numeric_limits<double>::min());  // ξ = 0: u = 0
  if (!(u < 1e-6)) {  // rare: a turn of more than 1e-3 rad in one step
    if (!(u < 1.0)) return;  // ξ along n: nothing left to rescale
    const double f = 1.0 / std::sqrt(1.0 - u);
    xi[0] *= f;
    xi[1] *= f;
    xi[2] *= f;
    return;
  }
  const double f = 1.0 + u * (0.5 + 0.375 * u);
  xi[0] *= f;
  xi[1] *= f;
  xi[2] *= f;
}
inline void rotate_spring_into_plane(Vec3& xi, const Vec3& n) {
  rotate_spring_into_plane(xi.data(), n.x(), n.y(), n.z());
}

// One evaluation of the law for a touching contact, on plain doubles (the form the contact
// pass inlines: the compiler keeps everything in registers). n = (nx, ny, nz) unit, v = v_rel,
// xi = the contact's stored spring (3 doubles, updated), `touching_before`: the contact existed
// at the previous evaluation (otherwise ξ starts from zero), sqrt_m_eff = √m*.
// Outputs the normal force f_n (>= 0, along +n on j) and the tangential force on j.
inline void viscous_contact(double nx, double ny, double nz, double delta, double vx, double vy,
                            double vz, double sqrt_m_eff, const ViscousCoefficients& c, double dt,
                            bool touching_before, double* xi, double& f_n, double& ftx,
                            double& fty, double& ftz) {
  const double v_n = vx * nx + vy * ny + vz * nz;
  f_n = c.k_n * delta - c.damp_n * sqrt_m_eff * v_n;
  if (f_n < 0.0) f_n = 0.0;
  const double vtx = vx - v_n * nx, vty = vy - v_n * ny, vtz = vz - v_n * nz;
  if (touching_before) {
    rotate_spring_into_plane(xi, nx, ny, nz);
  } else {
    xi[0] = xi[1] = xi[2] = 0.0;
  }
  xi[0] += vtx * dt;
  xi[1] += vty * dt;
  xi[2] += vtz * dt;
  const double cs = c.damp_s * sqrt_m_eff;
  ftx = -c.k_s * xi[0] - cs * vtx;
  fty = -c.k_s * xi[1] - cs * vty;
  ftz = -c.k_s * xi[2] - cs * vtz;
  const double limit = c.mu * f_n;
  const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
  if (ft2 > limit * limit) {  // Coulomb slip
    const double f = limit / std::sqrt(ft2);
    ftx *= f;
    fty *= f;
    ftz *= f;
    const double trial2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
    xi[0] = -c.inv_k_s * ftx;
    xi[1] = -c.inv_k_s * fty;
    xi[2] = -c.inv_k_s * ftz;
    // Never lengthen the spring on slip: when the dashpots (normal or tangential) raise the
    // Coulomb limit above the spring's own force, −F_t/k_s is longer than the displacement
    // actually stretched it, and that stores elastic energy no force paid for
    // (tests/dem_physics: the series-3 column gained 2e-7 J in one step without it).
    const double reset2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
    if (reset2 > trial2) {
      const double shrink = std::sqrt(trial2 / reset2);
      xi[0] *= shrink;
      xi[1] *= shrink;
      xi[2] *= shrink;
    }
  }
}

// The same law on Vec3 (for tests and non-hot callers).
inline ViscousForce viscous_contact(const Vec3& n, double delta, const Vec3& v_rel,
                                    double sqrt_m_eff, const ViscousCoefficients& c, double dt,
                                    bool touching_before, Vec3& xi) {
  ViscousForce out;
  viscous_contact(n.x(), n.y(), n.z(), delta, v_rel.x(), v_rel.y(), v_rel.z(), sqrt_m_eff, c, dt,
                  touching_before, xi.data(), out.f_n, out.f_t.x(), out.f_t.y(), out.f_t.z());
  return out;
}

// Elastic energy held by a contact: ½ k_n δ² + ½ k_s |ξ|², J.
inline double viscous_elastic_energy(const ViscousCoefficients& c, double delta, const Vec3& xi) {
  return 0.5 * c.k_n * delta * delta + 0.5 * c.k_s * xi.squaredNorm();
}

}  // namespace thixodem::dem
