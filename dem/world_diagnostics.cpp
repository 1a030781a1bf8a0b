// Diagnostics that are not on the hot path: energies, the list of current contacts, the
// description of a particle for error messages.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "dem/contact_law_rolling.hpp"
#include "dem/message_format.hpp"
#include "dem/world.hpp"

namespace thixodem::dem {
namespace {
std::string g(double x) { return format_number(x); }
std::string vec(const Vec3& v) { return format_vector(v); }
}  // namespace

EnergyReport World::energies() const {
  EnergyReport e;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    e.kinetic_translational += 0.5 * p_.mass[i] * p_.v[i].squaredNorm();
    const double I = p_.inv_inertia[i] > 0.0 ? 1.0 / p_.inv_inertia[i] : 0.0;
    e.kinetic_rotational += 0.5 * I * p_.omega[i].squaredNorm();
    e.gravitational -= p_.mass[i] * config_.gravity.dot(p_.x[i]);
  }
  for (std::size_t i = 0; i + 1 < pairs_.offset.size(); ++i)
    for (std::uint32_t k = pairs_.offset[i]; k < pairs_.offset[i + 1]; ++k) {
      if (!pairs_.touching[k]) continue;
      const std::uint32_t j = pairs_.j[k];
      const double delta = p_.radius[i] + p_.radius[j] - (p_.x[j] - p_.x[i]).norm();
      if (delta > 0.0) {
        e.elastic += viscous_elastic_energy(pp_coeffs_, delta, pairs_.xi[k]);
        const double ri = p_.radius[i], rj = p_.radius[j];
        e.elastic += rolling_elastic_energy(pp_coeffs_, ri * rj / (ri + rj), pairs_.roll[k]);
      }
    }
  for (std::size_t i = 0; i + 1 < wall_contacts_.offset.size(); ++i)
    for (std::uint32_t k = wall_contacts_.offset[i]; k < wall_contacts_.offset[i + 1]; ++k) {
      if (!wall_contacts_.touching[k]) continue;
      const WallElementWorld& el = elements_[wall_contacts_.element[k]];
      Vec3 cp, n;
      double dist;
      wall_closest_point(el, wall_state_[el.set], p_.x[i], cp, n, dist);
      const double delta = p_.radius[i] - dist;
      if (delta > 0.0) {
        e.elastic += viscous_elastic_energy(wall_state_[el.set].coeffs, delta, wall_contacts_.xi[k]);
        e.elastic += rolling_elastic_energy(wall_state_[el.set].coeffs, p_.radius[i], wall_contacts_.roll[k]);
      }
    }
  for (const StepExtension* x : extensions_) e.elastic_extensions += x->elastic_energy(*this);
  return e;
}

ContactStats World::contact_stats() const {
  ContactStats st;
  for (std::size_t i = 0; i + 1 < pairs_.offset.size(); ++i)
    for (std::uint32_t k = pairs_.offset[i]; k < pairs_.offset[i + 1]; ++k) {
      if (!pairs_.touching[k] || pairs_.state[k] == PairState::same_clump) continue;
      const std::uint32_t j = pairs_.j[k];
      const double delta = p_.radius[i] + p_.radius[j] - (p_.x[j] - p_.x[i]).norm();
      if (!(delta > 0.0)) continue;
      ++st.particle_particle;
      st.max_overlap_ratio = std::max(st.max_overlap_ratio, delta / std::min(p_.radius[i], p_.radius[j]));
    }
  for (std::size_t i = 0; i + 1 < wall_contacts_.offset.size(); ++i)
    for (std::uint32_t k = wall_contacts_.offset[i]; k < wall_contacts_.offset[i + 1]; ++k) {
      if (!wall_contacts_.touching[k]) continue;
      const WallElementWorld& el = elements_[wall_contacts_.element[k]];
      Vec3 cp, n;
      double dist;
      wall_closest_point(el, wall_state_[el.set], p_.x[i], cp, n, dist);
      const double delta = p_.radius[i] - dist;
      if (!(delta > 0.0)) continue;
      ++st.particle_wall;
      st.max_overlap_ratio = std::max(st.max_overlap_ratio, delta / p_.radius[i]);
    }
  return st;
}

double World::wall_work() const {
  double w = 0.0;
  for (const auto& s : wall_state_) w += s.work;
  return w;
}

std::vector<ContactInfo> World::contacts() const {
  std::vector<ContactInfo> out;
  for (std::size_t i = 0; i + 1 < pairs_.offset.size(); ++i)
    for (std::uint32_t k = pairs_.offset[i]; k < pairs_.offset[i + 1]; ++k) {
      const std::uint32_t j = pairs_.j[k];
      const Vec3 dx = p_.x[j] - p_.x[i];
      const double dist = dx.norm();
      const double delta = p_.radius[i] + p_.radius[j] - dist;
      if (!(delta > 0.0) && pairs_.state[k] == PairState::dispersed) continue;
      ContactInfo c;
      c.i = static_cast<std::uint32_t>(i);
      c.j = j;
      c.id_i = p_.id[i];
      c.id_j = p_.id[j];
      c.state = pairs_.state[k];
      c.law_slot = pairs_.law_slot[k];
      c.overlap = delta;
      c.normal = dist > 0.0 ? Vec3(dx / dist) : Vec3::UnitX();
      c.point = p_.x[i] + (p_.radius[i] - 0.5 * delta) * c.normal;
      c.spring_normal = delta > 0.0 ? pp_.k_n * delta : 0.0;
      c.spring_tangential = pairs_.touching[k] ? Vec3(-pp_.k_s * pairs_.xi[k]) : Vec3::Zero();
      out.push_back(c);
    }
  return out;
}

std::vector<WallContactInfo> World::wall_contacts() const {
  std::vector<WallContactInfo> out;
  for (std::size_t i = 0; i + 1 < wall_contacts_.offset.size(); ++i)
    for (std::uint32_t k = wall_contacts_.offset[i]; k < wall_contacts_.offset[i + 1]; ++k) {
      if (!wall_contacts_.touching[k]) continue;
      const WallElementWorld& el = elements_[wall_contacts_.element[k]];
      WallContactInfo c;
      double dist;
      wall_closest_point(el, wall_state_[el.set], p_.x[i], c.point, c.normal, dist);
      c.overlap = p_.radius[i] - dist;
      c.particle = static_cast<std::uint32_t>(i);
      c.id = p_.id[i];
      c.wall_set = el.set;
      c.element = wall_contacts_.element[k];
      out.push_back(c);
    }
  return out;
}

std::string World::describe_particle(std::size_t i) const {
  std::ostringstream s;
  s << "  particle id " << p_.id[i] << " (index " << i << "), radius " << g(p_.radius[i])
    << " m, mass " << g(p_.mass[i]) << " kg, class " << int(p_.class_id[i]) << ", clump "
    << p_.clump[i] << "\n";
  s << "    x = " << vec(p_.x[i]) << " m, v = " << vec(p_.v[i]) << " m/s, omega = "
    << vec(p_.omega[i]) << " rad/s\n";
  s << "    force = " << vec(p_.force[i]) << " N, torque = " << vec(p_.torque[i]) << " N m\n";
  s << "  last contacts (listed neighbours; * = touching at the last evaluation):";
  int shown = 0;
  for (std::size_t a = 0; a + 1 < pairs_.offset.size(); ++a)
    for (std::uint32_t k = pairs_.offset[a]; k < pairs_.offset[a + 1]; ++k) {
      const std::uint32_t b = pairs_.j[k];
      if (a != i && b != i) continue;
      const std::size_t o = a == i ? b : a;
      const double delta = p_.radius[a] + p_.radius[b] - (p_.x[b] - p_.x[a]).norm();
      s << "\n    " << (pairs_.touching[k] ? "* " : "  ") << "particle id " << p_.id[o] << " at "
        << vec(p_.x[o]) << " m, overlap " << g(delta) << " m, tangential spring "
        << vec(pairs_.xi[k]) << " m, state " << int(pairs_.state[k]);
      ++shown;
    }
  if (i + 1 < wall_contacts_.offset.size())
    for (std::uint32_t k = wall_contacts_.offset[i]; k < wall_contacts_.offset[i + 1]; ++k) {
      const WallElementWorld& el = elements_[wall_contacts_.element[k]];
      Vec3 cp, n;
      double dist;
      wall_closest_point(el, wall_state_[el.set], p_.x[i], cp, n, dist);
      s << "\n    " << (wall_contacts_.touching[k] ? "* " : "  ") << "wall '"
        << wall_defs_[el.set].name << "' element " << wall_contacts_.element[k] << ", overlap "
        << g(p_.radius[i] - dist) << " m, tangential spring " << vec(wall_contacts_.xi[k]) << " m";
      ++shown;
    }
  if (shown == 0) s << " none";
  return s.str();
}

}  // namespace thixodem::dem
