#pragma once
// Bonding every touching pair of a world: how `thixodem bench dem --bonded`, the bonded
// benchmarks and the bond tests make a fully flocculated bed. A benchmark and test helper
// (library thixodem_bench_support), not part of the engine: the coupling decides which pairs
// it bonds.
#include <cstddef>

#include "dem/bond_network.hpp"
#include "dem/world.hpp"

namespace thixodem::bench {

// Bonds every pair that touches now (overlap > 0, dispersed, not in one clump) through
// network.create_bonds. Returns the number of bonds created.
std::size_t bond_all_touching_pairs(dem::World& world, dem::BondNetwork& network);

}  // namespace thixodem::bench
