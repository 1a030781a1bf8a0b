#include "bench/support/bonding.hpp"

#include <vector>

namespace thixodem::bench {

std::size_t bond_all_touching_pairs(dem::World& world, dem::BondNetwork& network) {
  const dem::Particles& p = world.particles();
  std::vector<dem::IdPair> pairs;
  for (const dem::ContactInfo& c : world.contacts()) {
    if (!(c.overlap > 0.0) || c.state != dem::PairState::dispersed) continue;
    if (p.clump[c.i] >= 0 && p.clump[c.i] == p.clump[c.j]) continue;
    pairs.push_back({c.id_i, c.id_j});
  }
  return network.create_bonds(world, pairs).created;
}

}  // namespace thixodem::bench
