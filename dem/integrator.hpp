#pragma once
// Newton–Euler time integration of free spheres: velocity Verlet in kick–drift–kick form
// (identical to leapfrog on the half-step velocities), for translation and rotation alike
//     v(n+½) = v(n) + ½Δt F(n)/m,        ω(n+½) = ω(n) + ½Δt T(n)/I
//     x(n+1) = x(n) + Δt v(n+½)
//     F(n+1), T(n+1) from x(n+1) and the velocities v(n+½), ω(n+½)
//     v(n+1) = v(n+½) + ½Δt F(n+1)/m,    ω(n+1) = ω(n+½) + ½Δt T(n+1)/I
// Why this scheme: second order, symplectic for the conservative part (no energy drift, which
// the "energy never grows" tests rely on), one force evaluation per step, and the same as
// LAMMPS fix nve/sphere, so the benchmark compares like with like. The dashpots see the
// half-step velocities; the stability limit for that is dem/timestep.hpp's formula.
// Spheres have an isotropic inertia, so ω needs no Euler equations and no orientation is kept
// (orientations of rigid clumps are dem/clump_body.hpp's business).
#include "dem/vec3.hpp"

namespace thixodem::dem {

inline void kick(Vec3& v, Vec3& omega, const Vec3& force, const Vec3& torque, double inv_mass,
                 double inv_inertia, double half_dt) {
  v += (half_dt * inv_mass) * force;
  omega += (half_dt * inv_inertia) * torque;
}

inline void drift(Vec3& x, const Vec3& v, double dt) { x += dt * v; }

}  // namespace thixodem::dem
