#include "dem/particles.hpp"

#include <algorithm>

namespace thixodem::dem {

std::size_t Particles::add(const Vec3& position, double r, double rho, const Vec3& velocity,
                           const Vec3& angular_velocity) {
  const std::size_t i = size();
  x.push_back(position);
  v.push_back(velocity);
  omega.push_back(angular_velocity);
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  radius.push_back(r);
  density.push_back(rho);
  mass.push_back(0.0);
  inv_mass.push_back(0.0);
  inv_inertia.push_back(0.0);
  id.push_back(static_cast<std::uint32_t>(i));
  class_id.push_back(static_cast<std::uint8_t>(ParticleClass::dispersed));
  clump.push_back(-1);
  update_mass_properties(i);
  return i;
}

void Particles::update_mass_properties(std::size_t i) {
  mass[i] = sphere_mass(radius[i], density[i]);
  inv_mass[i] = mass[i] > 0.0 ? 1.0 / mass[i] : 0.0;
  const double I = sphere_inertia(mass[i], radius[i]);
  inv_inertia[i] = I > 0.0 ? 1.0 / I : 0.0;
}

namespace {
template <class T>
void apply_permutation(std::vector<T>& field, std::span<const std::uint32_t> old_index,
                       std::vector<T>& scratch) {
  scratch.resize(field.size());
  for (std::size_t k = 0; k < old_index.size(); ++k) scratch[k] = field[old_index[k]];
  field.swap(scratch);
}
}  // namespace

void Particles::permute(std::span<const std::uint32_t> old_index) {
  std::vector<Vec3> sv;
  apply_permutation(x, old_index, sv);
  apply_permutation(v, old_index, sv);
  apply_permutation(omega, old_index, sv);
  apply_permutation(force, old_index, sv);
  apply_permutation(torque, old_index, sv);
  std::vector<double> sd;
  apply_permutation(radius, old_index, sd);
  apply_permutation(density, old_index, sd);
  apply_permutation(mass, old_index, sd);
  apply_permutation(inv_mass, old_index, sd);
  apply_permutation(inv_inertia, old_index, sd);
  std::vector<std::uint32_t> su;
  apply_permutation(id, old_index, su);
  std::vector<std::uint8_t> sb;
  apply_permutation(class_id, old_index, sb);
  std::vector<std::int32_t> si;
  apply_permutation(clump, old_index, si);
}

}  // namespace thixodem::dem
