// Rigid clumps in the engine: merges and the per-step body integration (docs/BONDS_CLUMPS.md §7.8).
#include "dem/clump_system.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "dem/world.hpp"

namespace thixodem::dem {

double ClumpSystem::kinetic_energy() const {
  double e = 0.0;
  for (const ClumpBody& b : bodies_) e += clump_kinetic_energy(b);
  return e;
}

std::int32_t ClumpSystem::merge(World& world, std::span<const std::uint32_t> particle_ids) {
  if (!world.initialized()) throw std::logic_error("ClumpSystem::merge: initialize the world first");
  if (particle_ids.empty()) throw std::invalid_argument("clump merge: no particle given");
  Particles& p = world.particles();
  const std::size_t n = p.size();
  {
    std::vector<std::uint32_t> ids(particle_ids.begin(), particle_ids.end());
    std::sort(ids.begin(), ids.end());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      if (ids[k] >= n)
        throw std::invalid_argument("clump merge: unknown particle id " + std::to_string(ids[k]));
      if (k > 0 && ids[k] == ids[k - 1])
        throw std::invalid_argument("clump merge: particle " + std::to_string(ids[k]) +
                                    " appears more than once");
    }
  }
  // Free spheres as given; the clumps they belong to, whole, in ascending index order.
  std::vector<SphereState> spheres;
  std::vector<std::int32_t> absorbed;
  for (const std::uint32_t id : particle_ids) {
    const std::uint32_t i = world.index_of(id);
    if (p.clump[i] >= 0) {
      absorbed.push_back(p.clump[i]);
      continue;
    }
    spheres.push_back({id, p.x[i], p.v[i], p.omega[i], p.radius[i], p.mass[i]});
  }
  std::sort(absorbed.begin(), absorbed.end());
  absorbed.erase(std::unique(absorbed.begin(), absorbed.end()), absorbed.end());
  std::vector<const ClumpBody*> old;
  for (const std::int32_t c : absorbed) old.push_back(&bodies_[static_cast<std::size_t>(c)]);
  ClumpBody body = merge_into_clump(spheres, old);  // throws before any change

  std::vector<std::uint32_t> members;
  members.reserve(body.members.size());
  for (const ClumpMember& m : body.members) members.push_back(world.index_of(m.particle_id));
  // Loads of the current configuration (the last reduction): the first half kick of the next
  // step uses them, as the engine does for free particles.
  clump_clear_loads(body);
  for (const std::uint32_t k : members) clump_add_member_load(body, p.x[k], p.force[k], p.torque[k]);
  // Members take the rigid-body state (positions move by rounding only: x_com + R d = x).
  const Eigen::Matrix3d R = clump_rotation(body);
  const Vec3 omega = clump_omega(body);
  for (std::size_t k = 0; k < members.size(); ++k) {
    const std::uint32_t i = members[k];
    const Vec3 d = R * body.members[k].offset_body;
    p.x[i] = body.x_com + d;
    p.v[i] = body.v_com + omega.cross(d);
    p.omega[i] = omega;
  }

  // The new body takes the slot of the lowest absorbed clump (merging into an existing clump
  // keeps its index, and its members' marks), or a new slot at the end; every other absorbed
  // slot is filled by the body at the end (swap-remove, highest first: never one still to be
  // removed), whose members alone are renumbered. No other clump is touched.
  last_merge_ = MergeWork{};
  std::int32_t c_new;
  if (absorbed.empty()) {
    c_new = static_cast<std::int32_t>(bodies_.size());
    bodies_.push_back(std::move(body));
    index_.push_back(members);
  } else {
    c_new = absorbed.front();
    bodies_[static_cast<std::size_t>(c_new)] = std::move(body);
    index_[static_cast<std::size_t>(c_new)] = members;
    for (std::size_t k = absorbed.size(); k-- > 1;) remove_slot(world, absorbed[k]);
  }
  for (const std::uint32_t i : members)
    if (p.clump[i] != c_new) {
      world.set_clump(i, c_new);  // requests the rebuild that drops the member pairs
      ++last_merge_.members_marked;
    }

  // Listed member pairs stop interacting now; the rebuild requested by set_clump drops them.
  std::vector<std::uint32_t> sorted = members;
  std::sort(sorted.begin(), sorted.end());
  const PairList& list = world.pair_list();
  std::vector<std::uint32_t> partners;
  for (const std::uint32_t a : sorted) {
    if (static_cast<std::size_t>(a) + 1 >= list.offset.size()) continue;
    partners.clear();
    for (std::uint32_t e = list.offset[a]; e < list.offset[a + 1]; ++e)
      if (std::binary_search(sorted.begin(), sorted.end(), list.j[e])) partners.push_back(list.j[e]);
    for (const std::uint32_t b : partners) world.set_pair_state(a, b, PairState::same_clump, -1);
  }
  return c_new;
}

void ClumpSystem::remove_slot(World& world, std::int32_t c) {
  const auto last = static_cast<std::int32_t>(bodies_.size()) - 1;
  if (c != last) {
    bodies_[static_cast<std::size_t>(c)] = std::move(bodies_.back());
    index_[static_cast<std::size_t>(c)] = std::move(index_.back());
    for (const std::uint32_t i : index_[static_cast<std::size_t>(c)]) {
      world.set_clump(i, c);
      ++last_merge_.members_marked;
    }
    ++last_merge_.bodies_moved;
  }
  bodies_.pop_back();
  index_.pop_back();
}

void ClumpSystem::mark_members(World& world) {
  const Particles& p = world.particles();
  for (std::size_t c = 0; c < bodies_.size(); ++c)
    for (const std::uint32_t i : index_[c]) {
      // set_clump requests a rebuild (and derives the class): only where the index changes
      if (p.clump[i] != static_cast<std::int32_t>(c)) world.set_clump(i, static_cast<std::int32_t>(c));
    }
}

void ClumpSystem::restore(World& world, const ClumpSystemCheckpoint& c) {
  if (!world.initialized()) throw std::logic_error("ClumpSystem::restore: initialize the world first");
  const std::size_t n = world.particles().size();
  std::vector<std::vector<std::uint32_t>> index(c.bodies.size());
  for (std::size_t k = 0; k < c.bodies.size(); ++k) {
    if (c.bodies[k].members.empty())
      throw std::invalid_argument("clump checkpoint: clump " + std::to_string(k) + " has no member");
    for (const ClumpMember& m : c.bodies[k].members) {
      if (m.particle_id >= n)
        throw std::invalid_argument("clump checkpoint: unknown particle id " +
                                    std::to_string(m.particle_id));
      index[k].push_back(world.index_of(m.particle_id));
    }
  }
  bodies_ = c.bodies;
  index_ = std::move(index);
  mark_members(world);
}

void ClumpSystem::on_reorder(std::span<const std::uint32_t> old_index) {
  std::vector<std::uint32_t> new_of_old(old_index.size());
  for (std::size_t k = 0; k < old_index.size(); ++k) new_of_old[old_index[k]] = static_cast<std::uint32_t>(k);
  for (auto& members : index_)
    for (std::uint32_t& i : members) i = new_of_old[i];
}

void ClumpSystem::after_drift(World& world) {
  if (bodies_.empty()) return;
  Particles& p = world.particles();
  const double dt = world.dt_s();
  const auto nc = static_cast<std::int64_t>(bodies_.size());
#pragma omp parallel for schedule(static) num_threads(world.threads()) if (nc > 64)
  for (std::int64_t cc = 0; cc < nc; ++cc) {
    const auto c = static_cast<std::size_t>(cc);
    ClumpBody& b = bodies_[c];
    clump_half_kick(b, 0.5 * dt);
    clump_drift(b, dt);
    const Eigen::Matrix3d R = clump_rotation(b);
    const Vec3 omega = clump_omega(b);
    const std::vector<std::uint32_t>& members = index_[c];
    for (std::size_t k = 0; k < members.size(); ++k) {
      const std::uint32_t i = members[k];
      const Vec3 d = R * b.members[k].offset_body;
      p.x[i] = b.x_com + d;
      p.v[i] = b.v_com + omega.cross(d);
      p.omega[i] = omega;
    }
  }
}

void ClumpSystem::after_kick(World& world) {
  if (bodies_.empty()) return;
  Particles& p = world.particles();
  const double dt = world.dt_s();
  const auto nc = static_cast<std::int64_t>(bodies_.size());
#pragma omp parallel for schedule(static) num_threads(world.threads()) if (nc > 64)
  for (std::int64_t cc = 0; cc < nc; ++cc) {
    const auto c = static_cast<std::size_t>(cc);
    ClumpBody& b = bodies_[c];
    const std::vector<std::uint32_t>& members = index_[c];
    // The members' reduced loads already hold m g (the engine adds it to every particle).
    clump_clear_loads(b);
    for (const std::uint32_t i : members) clump_add_member_load(b, p.x[i], p.force[i], p.torque[i]);
    clump_half_kick(b, 0.5 * dt);
    const Eigen::Matrix3d R = clump_rotation(b);
    const Vec3 omega = clump_omega(b);
    for (std::size_t k = 0; k < members.size(); ++k) {
      const std::uint32_t i = members[k];
      p.v[i] = b.v_com + omega.cross(R * b.members[k].offset_body);
      p.omega[i] = omega;
    }
  }
}

}  // namespace thixodem::dem
