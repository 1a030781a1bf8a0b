#include "coupling/topology_planner.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>

namespace thixodem::coupling {
namespace {

using dem::ParticleClass;

std::uint64_t mix(std::uint64_t z) {  // splitmix64 finaliser
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0U); }
  std::uint32_t find(std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// The planner's working copy of the topology: adjacency over the view's pairs, bond flags and
// counts, clump keys; every rule updates it, so later rules see earlier ones' effect.
struct Work {
  const TopologyView& view;
  std::vector<std::vector<std::uint32_t>> adj;  // pair indices per particle
  std::vector<std::uint8_t> bonded;             // per pair
  std::vector<std::uint32_t> bonds;             // per particle
  std::vector<std::int64_t> clump;              // per particle (new clumps get fresh keys)
  std::vector<double> shear;
  std::vector<std::uint64_t> hash;

  Work(const TopologyView& v, std::uint64_t seed)
      : view(v), adj(v.size()), bonded(v.pairs.size()), bonds(v.size(), 0), clump(v.size()),
        shear(v.size()), hash(v.size()) {
    for (std::size_t k = 0; k < v.size(); ++k) {
      clump[k] = v.clump[k];
      shear[k] = std::isfinite(v.local_shear[k]) ? v.local_shear[k] : 0.0;
      hash[k] = mix(v.id[k] ^ mix(seed));
    }
    for (std::size_t e = 0; e < v.pairs.size(); ++e) {
      const auto& p = v.pairs[e];
      adj[p.a].push_back(static_cast<std::uint32_t>(e));
      adj[p.b].push_back(static_cast<std::uint32_t>(e));
      bonded[e] = p.bonded ? 1 : 0;
      if (p.bonded) {
        ++bonds[p.a];
        ++bonds[p.b];
      }
    }
  }
  std::uint32_t other(std::uint32_t e, std::uint32_t k) const {
    return view.pairs[e].a == k ? view.pairs[e].b : view.pairs[e].a;
  }
  ParticleClass cls(std::uint32_t k) const {
    return clump[k] >= 0 ? ParticleClass::clumped
                         : (bonds[k] > 0 ? ParticleClass::flocculated : ParticleClass::dispersed);
  }
  bool bondable(std::uint32_t k) const { return cls(k) != ParticleClass::dispersed; }
  bool same_clump(std::uint32_t a, std::uint32_t b) const { return clump[a] >= 0 && clump[a] == clump[b]; }
  dem::IdPair ids(std::uint32_t e) const { return {view.id[view.pairs[e].a], view.id[view.pairs[e].b]}; }
};

}  // namespace

std::vector<ParticleClass> classes_of(const TopologyView& view) {
  std::vector<std::uint32_t> bonds(view.size(), 0);
  for (const auto& p : view.pairs)
    if (p.bonded) {
      ++bonds.at(p.a);
      ++bonds.at(p.b);
    }
  std::vector<ParticleClass> c(view.size());
  for (std::size_t k = 0; k < view.size(); ++k)
    c[k] = view.clump[k] >= 0 ? ParticleClass::clumped
                              : (bonds[k] > 0 ? ParticleClass::flocculated : ParticleClass::dispersed);
  return c;
}

kinetics::DiscreteCounts count_classes(std::span<const ParticleClass> classes) {
  kinetics::DiscreteCounts n;
  for (ParticleClass c : classes)
    (c == ParticleClass::clumped ? n.clumped
                                 : c == ParticleClass::flocculated ? n.flocculated : n.dispersed)++;
  return n;
}

TopologyPlan plan_topology(const TopologyView& view, const kinetics::DiscreteCounts& target,
                           std::uint64_t seed) {
  const std::size_t n = view.size();
  if (view.clump.size() != n || view.local_shear.size() != n)
    throw std::invalid_argument("plan_topology: id, clump and local_shear need one entry per particle");
  for (const auto& p : view.pairs)
    if (p.a >= n || p.b >= n || p.a == p.b)
      throw std::invalid_argument("plan_topology: a pair names a particle outside the view (or itself)");
  if (target.clumped < 0 || target.flocculated < 0 || target.dispersed < 0 ||
      target.clumped + target.flocculated + target.dispersed != static_cast<long>(n))
    throw std::invalid_argument("plan_topology: the target counts must be >= 0 and sum to the " +
                                std::to_string(n) + " particles of the view");

  Work w(view, seed);
  TopologyPlan plan;
  plan.before = count_classes(classes_of(view));
  auto by_hash = [&](std::uint32_t a, std::uint32_t b) {
    return w.hash[a] != w.hash[b] ? w.hash[a] < w.hash[b] : view.id[a] < view.id[b];
  };

  // ---- rule 1: clumps grow ----
  long want_c = target.clumped;
  if (want_c < plan.before.clumped) {
    plan.clumped_excess = plan.before.clumped - want_c;
    want_c = plan.before.clumped;
  }
  long new_c = want_c - plan.before.clumped;
  if (new_c > 0) {
    std::vector<std::uint32_t> from_f, from_d;
    for (std::uint32_t k = 0; k < n; ++k) {
      if (w.cls(k) == ParticleClass::flocculated) from_f.push_back(k);
      if (w.cls(k) == ParticleClass::dispersed) from_d.push_back(k);
    }
    std::sort(from_f.begin(), from_f.end(), by_hash);
    std::sort(from_d.begin(), from_d.end(), by_hash);
    std::vector<std::uint8_t> is_new(n, 0);
    std::vector<std::uint32_t> chosen;
    for (auto* list : {&from_f, &from_d})
      for (std::uint32_t k : *list) {
        if (static_cast<long>(chosen.size()) == new_c) break;
        chosen.push_back(k);
        is_new[k] = 1;
      }
    // the touching components of new and existing clumped particles
    UnionFind uf(n);
    for (const auto& p : view.pairs) {
      if (!p.touching) continue;
      const bool a_in = is_new[p.a] || w.clump[p.a] >= 0, b_in = is_new[p.b] || w.clump[p.b] >= 0;
      if (a_in && b_in && (is_new[p.a] || is_new[p.b])) uf.unite(p.a, p.b);
    }
    // members of one existing clump are one component already
    std::map<std::int64_t, std::uint32_t> clump_root;
    for (std::uint32_t k = 0; k < n; ++k)
      if (w.clump[k] >= 0) {
        auto [it, fresh] = clump_root.emplace(w.clump[k], k);
        if (!fresh) uf.unite(it->second, k);
      }
    std::map<std::uint32_t, std::vector<std::uint32_t>> groups;  // root → new members + one per old clump
    std::map<std::uint32_t, std::vector<std::int64_t>> seen_clumps;
    for (std::uint32_t k : chosen) groups[uf.find(k)].push_back(view.id[k]);
    for (const auto& [key, k] : clump_root) {
      const std::uint32_t root = uf.find(k);
      if (groups.count(root)) groups[root].push_back(view.id[k]);
    }
    std::int64_t next_key = 0;
    for (std::int64_t c : w.clump) next_key = std::max(next_key, c + 1);
    for (auto& [root, ids] : groups) {
      std::sort(ids.begin(), ids.end());
      plan.merges.push_back(ids);
      // the merged clump's members in the working copy
      const std::int64_t key = next_key++;
      for (std::uint32_t k = 0; k < n; ++k)
        if ((is_new[k] || w.clump[k] >= 0) && uf.find(k) == root) w.clump[k] = key;
    }
    plan.new_clumped = chosen.size();
  }
  // bonds whose two particles are now in one clump end there (the engine absorbs them)
  for (std::size_t e = 0; e < view.pairs.size(); ++e)
    if (w.bonded[e] && w.same_clump(view.pairs[e].a, view.pairs[e].b)) {
      w.bonded[e] = 0;
      --w.bonds[view.pairs[e].a];
      --w.bonds[view.pairs[e].b];
    }

  // ---- rule 0: touching flocculated/clumped pairs hold bonds ----
  // (run again after rule 3, whose new flocculated particles may touch others)
  auto bond_touching_bondable_pairs = [&] {
    std::size_t made = 0;
    for (std::size_t e = 0; e < view.pairs.size(); ++e) {
      const auto& p = view.pairs[e];
      if (!p.touching || w.bonded[e] || w.same_clump(p.a, p.b)) continue;
      if (w.bondable(p.a) && w.bondable(p.b)) {
        w.bonded[e] = 1;
        ++w.bonds[p.a];
        ++w.bonds[p.b];
        ++made;
      }
    }
    return made;
  };
  plan.bonds_for_new_contacts = bond_touching_bondable_pairs();

  auto count_f = [&] {
    long f = 0;
    for (std::uint32_t k = 0; k < n; ++k) f += w.cls(k) == ParticleClass::flocculated ? 1 : 0;
    return f;
  };
  const long want_f = std::max(0L, target.flocculated - plan.clumped_excess);
  long have_f = count_f();

  // ---- rule 2: disperse where the shear is highest ----
  if (have_f > want_f) {
    std::vector<std::uint32_t> cand;
    for (std::uint32_t k = 0; k < n; ++k)
      if (w.cls(k) == ParticleClass::flocculated) cand.push_back(k);
    std::sort(cand.begin(), cand.end(), [&](std::uint32_t a, std::uint32_t b) {
      return w.shear[a] != w.shear[b] ? w.shear[a] > w.shear[b] : by_hash(a, b);
    });
    long deficit = have_f - want_f;
    for (std::uint32_t k : cand) {
      if (deficit == 0) break;
      if (w.cls(k) != ParticleClass::flocculated) continue;  // dispersed as a neighbour already
      long cost = 1;
      for (std::uint32_t e : w.adj[k]) {
        const std::uint32_t q = w.other(e, k);
        if (w.bonded[e] && w.cls(q) == ParticleClass::flocculated && w.bonds[q] == 1) ++cost;
      }
      if (cost > deficit) continue;
      for (std::uint32_t e : w.adj[k]) {
        if (!w.bonded[e]) continue;
        w.bonded[e] = 0;
        --w.bonds[view.pairs[e].a];
        --w.bonds[view.pairs[e].b];
      }
      deficit -= cost;
      plan.dispersed_by_rule += static_cast<std::size_t>(cost);
    }
  }

  // ---- rule 3: flocculate where the shear is lowest ----
  if (have_f < want_f) {
    std::vector<std::uint32_t> cand;
    for (std::uint32_t k = 0; k < n; ++k)
      if (w.cls(k) == ParticleClass::dispersed) cand.push_back(k);
    std::sort(cand.begin(), cand.end(), [&](std::uint32_t a, std::uint32_t b) {
      return w.shear[a] != w.shear[b] ? w.shear[a] < w.shear[b] : by_hash(a, b);
    });
    long need = want_f - have_f;
    auto bond = [&](std::uint32_t e) {
      w.bonded[e] = 1;
      ++w.bonds[view.pairs[e].a];
      ++w.bonds[view.pairs[e].b];
    };
    bool progress = true;
    while (need > 0 && progress) {
      progress = false;
      for (std::uint32_t k : cand) {
        if (need == 0) break;
        if (w.cls(k) != ParticleClass::dispersed) continue;
        bool has_partner = false;
        for (std::uint32_t e : w.adj[k])
          if (view.pairs[e].touching && w.bondable(w.other(e, k))) has_partner = true;
        if (has_partner) {
          for (std::uint32_t e : w.adj[k])
            if (view.pairs[e].touching && !w.bonded[e] && w.bondable(w.other(e, k))) bond(e);
          --need;
          ++plan.flocculated_by_rule;
          progress = true;
        } else if (need >= 2) {
          // a pair of dispersed particles: the calmest touching partner
          std::int64_t best = -1;
          for (std::uint32_t e : w.adj[k]) {
            const std::uint32_t q = w.other(e, k);
            if (!view.pairs[e].touching || w.cls(q) != ParticleClass::dispersed) continue;
            if (best < 0) {
              best = e;
              continue;
            }
            const std::uint32_t b = w.other(static_cast<std::uint32_t>(best), k);
            if (w.shear[q] != w.shear[b] ? w.shear[q] < w.shear[b] : by_hash(q, b)) best = e;
          }
          if (best < 0) continue;
          bond(static_cast<std::uint32_t>(best));
          need -= 2;
          plan.flocculated_by_rule += 2;
          progress = true;
        }
      }
    }
  }

  bond_touching_bondable_pairs();  // rule 0 for the particles rule 3 flocculated

  // the plan is the difference between the view's bonds and the working copy's (a bond made by
  // rule 0 and removed again by rule 2 appears in neither list; bonds absorbed into a clump
  // are ended by the engine's merge)
  for (std::size_t e = 0; e < view.pairs.size(); ++e) {
    const auto& p = view.pairs[e];
    if (w.bonded[e] && !p.bonded) plan.create_bonds.push_back(w.ids(static_cast<std::uint32_t>(e)));
    if (!w.bonded[e] && p.bonded && !w.same_clump(p.a, p.b))
      plan.delete_bonds.push_back(w.ids(static_cast<std::uint32_t>(e)));
  }
  std::vector<ParticleClass> final_class(n);
  for (std::uint32_t k = 0; k < n; ++k) final_class[k] = w.cls(k);
  plan.achieved = count_classes(final_class);
  plan.unmet_flocculated = want_f - plan.achieved.flocculated;
  return plan;
}

}  // namespace thixodem::coupling
