// The bond network: its contact-pass kernel, break queue, topology operations
// (docs/BONDS_CLUMPS.md §7).
#include "dem/bond_network.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "dem/world.hpp"

namespace thixodem::dem {

std::string_view to_string(BondEnd cause) noexcept {
  switch (cause) {
    case BondEnd::tensile:
      return "tensile";
    case BondEnd::shear:
      return "shear";
    case BondEnd::tensile_and_shear:
      return "tensile_and_shear";
    case BondEnd::separated:
      return "separated beyond list reach";
    case BondEnd::absorbed_into_clump:
      return "absorbed into clump";
    case BondEnd::deleted:
      return "deleted";
  }
  return "unknown";
}

std::string_view to_string(BondRefusal why) noexcept {
  switch (why) {
    case BondRefusal::unknown_particle:
      return "unknown particle id";
    case BondRefusal::same_particle:
      return "a particle cannot be bonded to itself";
    case BondRefusal::same_clump:
      return "both particles are in the same clump";
    case BondRefusal::already_bonded:
      return "already bonded";
    case BondRefusal::not_listed:
      return "not in the neighbour list (farther apart than r_i + r_j + skin)";
  }
  return "unknown";
}

namespace {

std::string g(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

bool same_clump(const Particles& p, std::uint32_t i, std::uint32_t j) {
  return p.clump[i] >= 0 && p.clump[i] == p.clump[j];
}

// Contact-plane geometry of a bond from the current positions (conventions of
// dem/parallel_bond.hpp: n from i to j, arms to the middle of the gap or overlap).
struct BondGeometryNow {
  Vec3 n;
  double overlap, arm_i, arm_j;
};
THIXODEM_BOND_INLINE BondGeometryNow geometry_now(const Vec3& x_i, const Vec3& x_j, double r_i,
                                                  double r_j) {
  const Vec3 dx = x_j - x_i;
  const double dist = std::sqrt(dx.squaredNorm());
  const double delta = r_i + r_j - dist;
  return {dx * (1.0 / dist), delta, r_i - 0.5 * delta, r_j - 0.5 * delta};
}

}  // namespace

double bonded_pair_max_angular_frequency(const BondState& b, const BondLaw& law, double k_c_n,
                                         double k_c_s, double m_i, double m_j, double I_i,
                                         double I_j, double arm_i, double arm_j) {
  // The bound of dem/parallel_bond.cpp with the contact's springs in parallel: the contact's
  // normal spring adds to k_n, its tangential spring acts at the same contact point as the
  // bond's shear spring (sliding + rolling block); the contact has no moment springs.
  const double inv_m = 1.0 / m_i + 1.0 / m_j;
  const double inv_I = 1.0 / I_i + 1.0 / I_j;
  const double normal = (law.k_n + k_c_n) * inv_m;
  const double twist = twisting_stiffness(b, law) * inv_I;
  const double in_plane = (law.k_s + k_c_s) * (inv_m + arm_i * arm_i / I_i + arm_j * arm_j / I_j) +
                          bending_stiffness(b, law) * inv_I;
  return std::sqrt(std::max({normal, twist, in_plane}));
}

BondNetwork::BondNetwork(const BondLaw& law) : law_(law) { check_bond_law(law_); }

void BondNetwork::ensure_sized(const World& world) {
  const std::size_t n = world.particles().size();
  if (bond_count_.size() != n) bond_count_.resize(n, 0U);
}

// ---------------------------------------------------------------------------------------------
// operations

BondCreation BondNetwork::create_bonds(World& world, std::span<const IdPair> pairs) {
  if (!world.initialized())
    throw std::logic_error("BondNetwork::create_bonds: initialize the world first (the pair list "
                           "decides which pairs can be bonded)");
  ensure_sized(world);
  const Particles& p = world.particles();
  const std::size_t n = p.size();
  BondCreation out;
  for (const IdPair& q : pairs) {
    auto refuse = [&](BondRefusal why) { out.refused.push_back({q, why}); };
    if (q.id_i >= n || q.id_j >= n) {
      refuse(BondRefusal::unknown_particle);
      continue;
    }
    const std::uint32_t i = world.index_of(q.id_i), j = world.index_of(q.id_j);
    if (i == j) {
      refuse(BondRefusal::same_particle);
      continue;
    }
    if (same_clump(p, i, j) || world.pair_state(i, j) == PairState::same_clump) {
      refuse(BondRefusal::same_clump);
      continue;
    }
    if (world.pair_state(i, j) == PairState::bonded) {
      refuse(BondRefusal::already_bonded);
      continue;
    }
    const auto slot = static_cast<std::int32_t>(bonds_.size());
    if (!world.set_pair_state(i, j, PairState::bonded, slot)) {
      refuse(BondRefusal::not_listed);
      continue;
    }
    const Vec3 n_ij = (p.x[j] - p.x[i]).normalized();
    bonds_.push_back(create_bond(i, j, p.radius[i], p.radius[j], n_ij, world.time_s(), law_));
    ++bond_count_[i];  // (the world derives the classes from the marked pair)
    ++bond_count_[j];
    ++out.created;
  }
  if (out.created > 0) recheck_or_undo_creation(world, bonds_.size() - out.created);
  return out;
}

void BondNetwork::recheck_or_undo_creation(World& world, std::size_t first_new) {
  // The new bonds (stiffer than the contacts alone) lower the critical step: an automatic Δt
  // follows; a fixed Δt now above it is refused and the creation undone (newest first).
  try {
    world.recheck_time_step();
  } catch (const SetupError& e) {
    const std::size_t created = bonds_.size() - first_new;
    for (std::size_t s = bonds_.size(); s-- > first_new;) {
      const BondState& b = bonds_[s];
      world.set_pair_state(b.i, b.j, PairState::dispersed, -1);
      --bond_count_[b.i];
      --bond_count_[b.j];
      bonds_.pop_back();
    }
    throw SetupError("bonding refused: the " + std::to_string(created) +
                     " new bonds (k_n = " + g(law_.k_n) + " N/m, k_s = " + g(law_.k_s) + " N/m) would make the fixed time step unstable; "
                     "no bond was created. " + e.what());
  }
}

std::int64_t BondNetwork::find(const World& world, std::uint32_t id_i, std::uint32_t id_j) const {
  const std::size_t n = world.particles().size();
  if (id_i >= n || id_j >= n || id_i == id_j) return -1;
  const std::uint32_t i = world.index_of(id_i), j = world.index_of(id_j);
  if (world.pair_state(i, j) != PairState::bonded) return -1;
  const std::int32_t slot = world.pair_law_slot(i, j);
  if (slot < 0 || static_cast<std::size_t>(slot) >= bonds_.size()) return -1;
  const BondState& b = bonds_[static_cast<std::size_t>(slot)];
  const bool match = (b.i == i && b.j == j) || (b.i == j && b.j == i);
  return match ? slot : -1;
}

BondDeletion BondNetwork::delete_bonds(World& world, std::span<const IdPair> pairs) {
  BondDeletion out;
  scratch_slots_.clear();
  for (const IdPair& q : pairs) {
    const std::int64_t s = find(world, q.id_i, q.id_j);
    if (s < 0)
      ++out.not_bonded;
    else
      scratch_slots_.push_back(static_cast<std::uint32_t>(s));
  }
  std::sort(scratch_slots_.begin(), scratch_slots_.end());
  scratch_slots_.erase(std::unique(scratch_slots_.begin(), scratch_slots_.end()),
                       scratch_slots_.end());
  out.deleted = scratch_slots_.size();
  scratch_causes_.assign(scratch_slots_.size(), BondEnd::deleted);
  end_bonds(world, scratch_slots_, scratch_causes_);
  return out;
}

void BondNetwork::set_bond_stiffness(World& world, double k_n, double k_s, StoredLoadPolicy policy) {
  BondLaw trial = law_;
  trial.k_n = k_n;
  trial.k_s = k_s;
  check_bond_law(trial);  // std::invalid_argument, nothing changed
  if (world.initialized() && !bonds_.empty()) {
    // the critical step depends on the law only (not on the stored loads): try it first
    const BondLaw old = law_;
    law_ = trial;
    try {
      world.recheck_time_step();
    } catch (const SetupError& e) {
      law_ = old;
      throw SetupError("bond stiffness k_n = " + g(k_n) + " N/m, k_s = " + g(k_s) +
                       " N/m refused (kept k_n = " + g(old.k_n) + ", k_s = " + g(old.k_s) +
                       " N/m): the fixed time step would be unstable. " + e.what());
    }
    law_ = old;
  }
  dem::set_bond_stiffness(law_, bonds_, k_n, k_s, policy);
}

void BondNetwork::set_bond_strength(double sigma_c_Pa, double tau_c_Pa) {
  BondLaw updated = law_;
  updated.sigma_c = sigma_c_Pa;
  updated.tau_c = tau_c_Pa;
  check_bond_law(updated);
  law_ = updated;
}

double BondNetwork::elastic_energy() const {
  double e = 0.0;
  for (const BondState& b : bonds_) e += bond_elastic_energy(b, law_);
  return e;
}

double BondNetwork::critical_time_step(const World& world) const {
  return critical_time_step_with(world, law_.k_n, law_.k_s);
}

double BondNetwork::critical_time_step_with(const World& world, double k_n, double k_s) const {
  if (bonds_.empty()) return std::numeric_limits<double>::infinity();
  const Particles& p = world.particles();
  const ContactParams& c = world.particle_params();
  BondLaw law = law_;
  law.k_n = k_n;
  law.k_s = k_s;
  double w_max = 0.0;
  for (const BondState& b : bonds_) {
    const double I_i = 1.0 / p.inv_inertia[b.i], I_j = 1.0 / p.inv_inertia[b.j];
    w_max = std::max(w_max, bonded_pair_max_angular_frequency(b, law, c.k_n, c.k_s, p.mass[b.i],
                                                              p.mass[b.j], I_i, I_j, p.radius[b.i],
                                                              p.radius[b.j]));
  }
  // Damping lowers the limit (dem/timestep.hpp: Δt_crit = (2/ω0)(√(1+ζ²) − ζ)). With the bond in
  // parallel the pair's damping ratio is below the contact's own (same dashpot, stiffer
  // spring), so the contact's larger ratio (normal C_n, tangential C_s √3.5) is a safe bound.
  const double zeta = std::max(c.C_n, c.C_s * std::sqrt(3.5));
  return (2.0 / w_max) * (std::sqrt(1.0 + zeta * zeta) - zeta);
}

double BondNetwork::time_step_ratio(const World& world) const {
  return world.dt_s() / critical_time_step(world);
}

// ---------------------------------------------------------------------------------------------
// topology changes

void BondNetwork::end_bonds(World& world, std::span<const std::uint32_t> slots,
                            std::span<const BondEnd> causes) {
  if (slots.empty()) return;
  const Particles& p = world.particles();
  const double t = world.time_s();
  // 1. log (in ascending slot order: independent of the thread count) and release the pairs
  const std::size_t dispersed_before = stress_breaks_.dispersed_ids.size();
  for (std::size_t k = 0; k < slots.size(); ++k) {
    const std::uint32_t s = slots[k];
    const BondState& b = bonds_[s];
    if (keep_log_) {
      const BondStress st = bond_stress(b, law_);
      const BondGeometryNow g = geometry_now(p.x[b.i], p.x[b.j], p.radius[b.i], p.radius[b.j]);
      BondEndRecord r;
      r.t_s = t;
      r.id_i = p.id[b.i];
      r.id_j = p.id[b.j];
      r.cause = causes[k];
      r.sigma_ratio = st.sigma_ratio;
      r.tau_ratio = st.tau_ratio;
      r.F_n = b.F_n;
      r.F_s = b.F_s.norm();
      r.M_n = b.M_n;
      r.M_s = b.M_s.norm();
      r.created_s = b.created_s;
      r.point = p.x[b.i] + g.arm_i * g.n;
      log_.push_back(r);
    }
    // The pair falls back to the viscous damping contact (it still collides). Only our own
    // mark is undone: a merge may already have set same_clump, a rebuild may have dropped it.
    if (world.pair_state(b.i, b.j) == PairState::bonded &&
        world.pair_law_slot(b.i, b.j) == static_cast<std::int32_t>(s))
      world.set_pair_state(b.i, b.j, PairState::dispersed, -1);
    --bond_count_[b.i];
    --bond_count_[b.j];
    // A break by strength: counted, and its particles that it left holding no bond (the world
    // has just derived their class) are the dispersals it caused.
    if (is_stress_break(causes[k])) {
      ++stress_breaks_.bonds;
      for (const std::uint32_t q : {b.i, b.j})
        if (p.class_id[q] == static_cast<std::uint8_t>(ParticleClass::dispersed))
          stress_breaks_.dispersed_ids.push_back(p.id[q]);
    }
  }
  if (stress_breaks_.dispersed_ids.size() != dispersed_before) {
    std::vector<std::uint32_t>& ids = stress_breaks_.dispersed_ids;
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  }
  // 2. remove from storage, highest slot first: the last bond moves into the hole (never one
  //    still to be removed, since those are all lower), and its pair's law_slot follows it.
  for (std::size_t k = slots.size(); k-- > 0;) {
    const std::uint32_t s = slots[k];
    const auto last = static_cast<std::uint32_t>(bonds_.size() - 1);
    if (s != last) {
      bonds_[s] = bonds_[last];
      const BondState& b = bonds_[s];
      if (world.pair_law_slot(b.i, b.j) == static_cast<std::int32_t>(last))
        world.set_pair_state(b.i, b.j, PairState::bonded, static_cast<std::int32_t>(s));
    }
    bonds_.pop_back();
  }
}

void BondNetwork::after_rebuild(World& world) {
  const Particles& p = world.particles();
  scratch_slots_.clear();
  scratch_causes_.clear();
  // Bonds inside one clump: the rigid body supersedes them (a merge always requests a rebuild,
  // so this runs before any force is computed with the two particles rigidly joined). Listed
  // first, so that this cause wins over "separated" (the list drops same-clump pairs).
  for (std::size_t s = 0; s < bonds_.size(); ++s)
    if (same_clump(p, bonds_[s].i, bonds_[s].j)) {
      scratch_slots_.push_back(static_cast<std::uint32_t>(s));
      scratch_causes_.push_back(BondEnd::absorbed_into_clump);
    }
  // Bonded pairs that the rebuild dropped. The engine's list keeps bonded pairs at any distance
  // (dem/neighbor_grid.cpp), so this is a safeguard: a bond whose pair cannot be found through
  // the list any more is ended.
  for (const LostPair& lp : world.lost_pairs()) {
    if (lp.state != PairState::bonded || lp.law_slot < 0 ||
        static_cast<std::size_t>(lp.law_slot) >= bonds_.size())
      continue;
    const BondState& b = bonds_[static_cast<std::size_t>(lp.law_slot)];
    const std::uint32_t a = p.id[b.i], c = p.id[b.j];
    if ((a == lp.id_i && c == lp.id_j) || (a == lp.id_j && c == lp.id_i)) {
      scratch_slots_.push_back(static_cast<std::uint32_t>(lp.law_slot));
      scratch_causes_.push_back(BondEnd::separated);
    }
  }
  if (!scratch_slots_.empty()) {
    std::vector<std::uint32_t> order(scratch_slots_.size());
    std::iota(order.begin(), order.end(), 0U);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t x, std::uint32_t y) { return scratch_slots_[x] < scratch_slots_[y]; });
    std::vector<std::uint32_t> slots;
    std::vector<BondEnd> causes;
    for (const std::uint32_t k : order) {
      if (!slots.empty() && slots.back() == scratch_slots_[k]) continue;  // first cause wins
      slots.push_back(scratch_slots_[k]);
      causes.push_back(scratch_causes_[k]);
    }
    end_bonds(world, slots, causes);
  }
  resort(world);
}

void BondNetwork::resort(World& world) {
  // Bonds in the pair list's entry order (rows by particle, already in cell order after a
  // renumbering): the contact pass then reads the bond storage sequentially. Usually the
  // identity between renumberings: then nothing moves.
  const std::size_t nb = bonds_.size();
  if (nb == 0) return;
  const PairList& l = world.pair_list();
  std::vector<std::uint32_t>& perm = scratch_slots_;
  perm.clear();
  bool identity = true;
  for (std::uint32_t i = 0; i + 1 < l.offset.size(); ++i)
    for (std::uint32_t e = l.offset[i]; e < l.offset[i + 1]; ++e) {
      if (l.state[e] != PairState::bonded) continue;
      const std::int32_t s = l.law_slot[e];
      if (s < 0 || static_cast<std::size_t>(s) >= nb) continue;
      identity = identity && static_cast<std::size_t>(s) == perm.size();
      perm.push_back(static_cast<std::uint32_t>(s));
    }
  if (perm.size() != nb) {
    // not every bond is listed (cannot happen after after_rebuild): sort by particle instead
    perm.resize(nb);
    std::iota(perm.begin(), perm.end(), 0U);
    auto key = [&](std::uint32_t s) {
      const BondState& b = bonds_[s];
      return std::pair(std::min(b.i, b.j), std::max(b.i, b.j));
    };
    std::sort(perm.begin(), perm.end(), [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
    identity = false;
  }
  if (identity) return;
  std::vector<BondState> sorted(nb);
  for (std::size_t s = 0; s < nb; ++s) sorted[s] = bonds_[perm[s]];
  bonds_.swap(sorted);
  for (std::size_t s = 0; s < nb; ++s) {
    if (perm[s] == s) continue;
    const BondState& b = bonds_[s];
    world.set_pair_state(b.i, b.j, PairState::bonded, static_cast<std::int32_t>(s));
  }
  perm.clear();
}

// ---------------------------------------------------------------------------------------------
// the step hooks

void BondNetwork::on_reorder(std::span<const std::uint32_t> old_index) {
  const std::size_t n = old_index.size();
  std::vector<std::uint32_t> new_of_old(n);
  for (std::size_t k = 0; k < n; ++k) new_of_old[old_index[k]] = static_cast<std::uint32_t>(k);
  for (BondState& b : bonds_) {
    b.i = new_of_old[b.i];
    b.j = new_of_old[b.j];
  }
  if (bond_count_.size() == n) {
    std::vector<std::uint32_t> c(n);
    for (std::size_t k = 0; k < n; ++k) c[k] = bond_count_[old_index[k]];
    bond_count_.swap(c);
  }
}

void BondNetwork::bookkeeping(World& world) {
  ensure_sized(world);
  if (world.rebuild_count() != seen_rebuild_) {
    after_rebuild(world);
    seen_rebuild_ = world.rebuild_count();
  }
}

StressBreaks BondNetwork::take_stress_breaks() {
  StressBreaks out = std::move(stress_breaks_);
  stress_breaks_ = StressBreaks{};
  return out;
}

BondedPass BondNetwork::begin_contact_pass(World& world, int buffers) {
  bookkeeping(world);
  queue_.resize(static_cast<std::size_t>(std::max(buffers, 1)));
  policy_ = BondPassPolicy{bonds_.data(), law_, queue_.data()};
  if (bonds_.empty()) return {};
  return {&bonded_range_kernel<BondPassPolicy>, &policy_};
}

void BondNetwork::end_of_step(World& world) {
  scratch_slots_.clear();
  for (std::vector<std::uint32_t>& q : queue_) {
    scratch_slots_.insert(scratch_slots_.end(), q.begin(), q.end());
    q.clear();
  }
  if (scratch_slots_.empty()) return;
  std::sort(scratch_slots_.begin(), scratch_slots_.end());
  scratch_slots_.erase(std::unique(scratch_slots_.begin(), scratch_slots_.end()),
                       scratch_slots_.end());
  std::vector<std::uint32_t> slots;
  std::vector<BondEnd> causes;
  slots.reserve(scratch_slots_.size());
  for (const std::uint32_t s : scratch_slots_) {
    const BreakMode m = bond_break_mode(bonds_[s], law_);
    if (m == BreakMode::none) continue;
    slots.push_back(s);
    causes.push_back(static_cast<BondEnd>(m));
  }
  end_bonds(world, slots, causes);
}

// ---------------------------------------------------------------------------------------------
// checkpoint

BondNetworkCheckpoint BondNetwork::checkpoint(const World& world) const {
  const Particles& p = world.particles();
  BondNetworkCheckpoint c;
  c.law = law_;
  c.bonds = bonds_;
  for (BondState& b : c.bonds) {
    b.i = p.id[b.i];
    b.j = p.id[b.j];
  }
  c.log = log_;
  return c;
}

void BondNetwork::restore(World& world, const BondNetworkCheckpoint& c) {
  if (!world.initialized())
    throw std::logic_error("BondNetwork::restore: initialize the world first");
  check_bond_law(c.law);
  const Particles& p = world.particles();
  const std::size_t n = p.size();
  for (const BondState& b : c.bonds)
    if (b.i >= n || b.j >= n || b.i == b.j)
      throw std::invalid_argument("bond checkpoint: bond between particle ids " +
                                  std::to_string(b.i) + " and " + std::to_string(b.j) +
                                  " does not fit this world (" + std::to_string(n) + " particles)");
  // Undo the marks of the bonds held now, then take over the checkpoint's.
  for (std::size_t s = 0; s < bonds_.size(); ++s) {
    const BondState& b = bonds_[s];
    if (world.pair_law_slot(b.i, b.j) == static_cast<std::int32_t>(s))
      world.set_pair_state(b.i, b.j, PairState::dispersed, -1);
  }
  ensure_sized(world);
  std::fill(bond_count_.begin(), bond_count_.end(), 0U);
  law_ = c.law;
  bonds_ = c.bonds;
  for (std::size_t s = 0; s < bonds_.size(); ++s) {
    BondState& b = bonds_[s];
    const std::uint32_t id_i = b.i, id_j = b.j;
    b.i = world.index_of(id_i);
    b.j = world.index_of(id_j);
    if (!world.set_pair_state(b.i, b.j, PairState::bonded, static_cast<std::int32_t>(s)))
      throw std::invalid_argument("bond checkpoint: particles " + std::to_string(id_i) + " and " +
                                  std::to_string(id_j) + " are not in the neighbour list");
    ++bond_count_[b.i];
    ++bond_count_[b.j];
  }
  log_ = c.log;
  stress_breaks_ = StressBreaks{};
  for (auto& q : queue_) q.clear();
  seen_rebuild_ = world.rebuild_count();
}

}  // namespace thixodem::dem
