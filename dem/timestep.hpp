#pragma once
// Critical time step of the explicit scheme (dem/integrator.hpp) for the stiffest contact and
// the lightest particles, damping included.
//
// For one linear contact of stiffness k on an effective mass m with damping ratio ζ, the
// velocity-Verlet step the engine uses (the damping force is evaluated with the half-step
// velocity) is, in terms of Ω = ω0 Δt, the map with trace 2 − Ω² − 2ζΩ and determinant 1 − 2ζΩ.
// Jury's conditions give stability exactly for
//     Ω < 2(√(1+ζ²) − ζ)   i.e.   Δt_crit = (2/ω0)(√(1+ζ²) − ζ),  ω0 = √(k/m).
// (tests/dem checks the threshold against the engine itself.)
// Modes checked, for the particle–particle law and every wall set's law:
//  * normal:     k_n on m* (two lightest particles: m1 m2/(m1+m2); a wall: the lightest m),
//                ζ = C_n;
//  * tangential: k_s on the sliding-plus-rolling mass of two spheres, 1/m_t = Σ(1/m + r²/I)
//                = 3.5/m*, so m_t = (2/7) m*; its dashpot c_s = 2 C_s √(m* k_s) gives the
//                mode the damping ratio C_s √(m*/m_t) = C_s √3.5.
//  * rolling (only with rolling resistance, dem/contact_law_rolling.hpp): k_r = 2.25 k_n μ_r² R*²
//                on the relative inertia I* of the two lightest spheres (a wall: I of the
//                lightest, R* = its radius), damping ratio η_r √3.5 (its dashpot is sized on
//                I_r = 3.5 I*). Undamped it would limit the step only for μ_r above about 0.85
//                (pairs) or 0.4 (walls) of equal spheres; with η_r = 0.3 and C_n = 0.3, above 0.66 and 0.33.
// A particle held by several contacts at once has higher frequencies than any single contact
// (a chain: √2×): that is what the safety factor is for (default 0.2, the usual DEM choice).
#include <string>
#include <vector>

#include "dem/contact_params.hpp"
#include "dem/particles.hpp"

namespace thixodem::dem {

// (2/ω0)(√(1+ζ²) − ζ) for stiffness k (N/m), mass m (kg), damping ratio ζ.
double oscillator_critical_step(double k, double m, double zeta);

struct CriticalStep {
  double dt_s = 0.0;        // the smallest critical step found
  std::string limited_by;   // e.g. "particle-wall 'beaker' tangential: k = 2e+06 N/m, m_t = ..."
};

struct LawForTimeStep {
  std::string name;  // "particle-particle", "wall 'beaker'"
  ContactParams params;
  bool wall = false;  // wall contacts: m* = m of the particle
};

// The critical step over all laws for the particles present (only free, non-clumped
// particles matter for now; clump bodies are heavier, so the bound stays safe).
CriticalStep critical_time_step(const Particles& particles, const std::vector<LawForTimeStep>& laws);

}  // namespace thixodem::dem
