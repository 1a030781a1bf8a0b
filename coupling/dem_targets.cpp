#include "coupling/dem_targets.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace thixodem::coupling {
namespace {

// SplitMix64 finaliser: a well-mixed 64-bit hash of (id, seed).
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

DemTargets dem_targets(const kinetics::KineticParameters& params,
                       const kinetics::PopulationState& state, std::size_t n_particles) {
  DemTargets t;
  t.counts = kinetics::discrete_counts_eq15(static_cast<long>(n_particles), state.x_h, state.x_f,
                                            state.x_d);
  t.bond = kinetics::bond_stiffness_eq16_17(params, state.x_f);
  return t;
}

ReclassificationPlan plan_reclassification(std::span<const std::uint8_t> class_id,
                                           std::span<const std::uint32_t> id,
                                           const kinetics::DiscreteCounts& target,
                                           std::uint64_t seed) {
  const std::size_t n = class_id.size();
  if (id.size() != n) throw std::invalid_argument("plan_reclassification: id and class sizes differ");
  if (target.clumped < 0 || target.flocculated < 0 || target.dispersed < 0 ||
      target.clumped + target.flocculated + target.dispersed != static_cast<long>(n))
    throw std::invalid_argument("plan_reclassification: target counts must be >= 0 and sum to " +
                                std::to_string(n));

  // Members of each class, in hash order (the order in which they are picked to move).
  std::vector<std::uint32_t> members[3];
  for (std::size_t k = 0; k < n; ++k) {
    if (class_id[k] > 2) throw std::invalid_argument("plan_reclassification: class id > 2");
    members[class_id[k]].push_back(static_cast<std::uint32_t>(k));
  }
  for (auto& m : members)
    std::sort(m.begin(), m.end(), [&](std::uint32_t a, std::uint32_t b) {
      const std::uint64_t ha = mix(id[a] ^ mix(seed)), hb = mix(id[b] ^ mix(seed));
      return ha != hb ? ha < hb : id[a] < id[b];
    });

  ReclassificationPlan plan;
  constexpr auto D = dem::ParticleClass::dispersed;
  constexpr auto F = dem::ParticleClass::flocculated;
  constexpr auto C = dem::ParticleClass::clumped;
  std::size_t next[3] = {0, 0, 0};  // next candidate to move out of each class
  auto move = [&](dem::ParticleClass from, dem::ParticleClass to, long how_many) {
    auto& list = members[static_cast<int>(from)];
    auto& k = next[static_cast<int>(from)];
    for (long m = 0; m < how_many; ++m, ++k)
      plan.changes.push_back({id[list[k]], from, to});
  };

  long have[3] = {static_cast<long>(members[0].size()), static_cast<long>(members[1].size()),
                  static_cast<long>(members[2].size())};
  // 1–2: clumped grows only, from flocs first.
  long want_c = target.clumped;
  if (want_c < have[2]) {
    plan.clumped_excess = have[2] - want_c;
    want_c = have[2];
  }
  const long new_c = want_c - have[2];
  const long from_f = std::min(new_c, have[1]);
  move(F, C, from_f);
  move(D, C, new_c - from_f);
  have[1] -= from_f;
  have[0] -= new_c - from_f;
  have[2] = want_c;
  // 3: flocculated ↔ dispersed. With a clumped excess the flocculated target is lowered first
  // (the excess particles were meant to be flocculated or dispersed; flocs are reduced first
  // because hydration consumes flocs).
  const long want_f = std::max(0L, target.flocculated - plan.clumped_excess);
  const long want_d = static_cast<long>(n) - want_c - want_f;
  if (have[1] > want_f) move(F, D, have[1] - want_f);
  else if (have[0] > want_d) move(D, F, have[0] - want_d);

  plan.achieved = {want_c, want_f, want_d};
  return plan;
}

}  // namespace thixodem::coupling
