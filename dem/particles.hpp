#pragma once
// Spherical particles, stored as a structure of arrays: one std::vector per field, indexed by
// the particle's *current index*. The engine renumbers particles now and then (spatial
// re-ordering for cache locality, dem/neighbor_grid.hpp), so anything that must survive a
// renumbering refers to a particle by its persistent `id` (World::index_of(id) maps back).
//
// Units: SI throughout (m, kg, s, N, N·m, rad/s). radius is a RADIUS (audit convention 5: the
// paper's Table 3 "r (mm) 1.5–3.0" is read as a radius, not a diameter).
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "dem/vec3.hpp"

namespace thixodem::dem {

// The paper's three particle states (its Fig. 1). World derives it from the topology and is
// its one writer (World::class_of_id: in a clump → clumped, holding a bond → flocculated, else
// dispersed); it is for output and for the coupling layer. Which contact law a pair gets is
// the pair's PairState.
enum class ParticleClass : std::uint8_t { dispersed = 0, flocculated = 1, clumped = 2 };

inline double sphere_mass(double radius, double density) {
  return density * (4.0 / 3.0) * std::numbers::pi * radius * radius * radius;
}
// Solid sphere about a diameter: (2/5) m r².
inline double sphere_inertia(double mass, double radius) { return 0.4 * mass * radius * radius; }

struct Particles {
  // state
  std::vector<Vec3> x;      // centre, m
  std::vector<Vec3> v;      // velocity, m/s
  std::vector<Vec3> omega;  // angular velocity, rad/s (world frame)
  // total load of the last force evaluation: contacts + gravity (+ extensions), N and N·m
  // about the particle's own centre. The first half-kick of a step uses these.
  std::vector<Vec3> force;
  std::vector<Vec3> torque;
  // properties
  std::vector<double> radius;       // m
  std::vector<double> density;      // kg/m³
  std::vector<double> mass;         // kg
  std::vector<double> inv_mass;     // 1/kg
  std::vector<double> inv_inertia;  // 1/(kg·m²), isotropic sphere
  std::vector<std::uint32_t> id;    // persistent id (insertion order), survives re-ordering
  std::vector<std::uint8_t> class_id;  // ParticleClass as a byte (0, 1, 2); written by World only
  std::vector<std::int32_t> clump;     // clump index, −1 = free particle (moved by the integrator)

  std::size_t size() const noexcept { return x.size(); }

  // Appends a sphere; mass and inertia follow from radius and density. Returns its index.
  // No validation here (World::initialize validates everything with a clear message).
  std::size_t add(const Vec3& position, double r, double rho, const Vec3& velocity = Vec3::Zero(),
                  const Vec3& angular_velocity = Vec3::Zero());

  // Renumbers: new index k takes the particle that had index old_index[k] (a permutation).
  void permute(std::span<const std::uint32_t> old_index);

  // Recomputes mass, inv_mass and inv_inertia from radius and density (after a change of r or ρ).
  void update_mass_properties(std::size_t i);
};

}  // namespace thixodem::dem
