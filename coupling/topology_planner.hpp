#pragma once
// Reclassification (the third part of a macro step): turn Eq 15's target counts into the DEM
// topology that realises them — which bonds to make and delete, which particles to merge into
// clumps — from the DEM's state as it is now.
//
// In the DEM a particle's class follows from its topology (dem::World derives it): a member of
// a clump is clumped; a free particle holding at least one parallel bond is flocculated; any
// other is dispersed. So the plan is written in topology, never in classes, and the counts it
// reaches are counted the same way.
//
// The rules (documented in docs/COUPLING.md with their reasons):
//  0. Interactions follow the classes (paper §2.1, Fig. 1): every touching pair of two
//     flocculated or clumped particles (not in one clump) holds a parallel bond; so a contact
//     that formed during the last macro step between two such particles is bonded now.
//  1. Clumps grow, never split (hydrate bonds are permanent): when the target asks for more
//     clumped particles, new ones are drawn from the flocculated particles first, then from the
//     dispersed (hydration consumes flocs: the population ODE's default draw), in a seeded
//     hash order of the persistent ids (spatially unbiased, independent of the engine's
//     numbering). Each new clumped particle is merged with the clumped particles it touches
//     (new ones, or existing clumps, which are merged whole): the touching components form
//     the clumps. A new clumped particle that touches none is a clump of one. When the target
//     asks for fewer clumped particles than exist, the excess stays clumped and is reported.
//  2. Dispersal where the shear is: when there are more flocculated particles than the target,
//     the ones with the highest local shear rate lose all their bonds first (ties: hash
//     order). A neighbour whose only bond that was becomes dispersed too; a candidate whose
//     dispersal would overshoot the target is skipped for one that does not.
//  3. Flocculation where it is calm: when there are fewer, dispersed particles with the lowest
//     local shear rate are bonded to every flocculated or clumped particle they touch; one
//     that touches none is bonded to a touching dispersed particle (both become flocculated)
//     when two more are wanted. Passes repeat until the target is met or nothing can move.
//
// Bonds broken by the DEM itself (σ ≥ σ_c or τ ≥ τ_c) are not counted a second time: the plan
// starts from the classes the DEM has after its breaks. A stress break has already dispersed
// its particles (where the stress was); rule 2 then disperses only what the kinetics ask for
// beyond it, and when the DEM broke more than the kinetics' shear term, rule 3 restores the
// kinetics' count where the shear is lowest. The kinetics are the authority on how many; the
// DEM decides where.
#include <cstdint>
#include <span>
#include <vector>

#include "dem/bond_network.hpp"
#include "dem/particles.hpp"
#include "kinetics/discrete_classes.hpp"

namespace thixodem::coupling {

// The DEM's state as the planner needs it, by particle position k in these arrays (any order).
struct TopologyView {
  std::vector<std::uint32_t> id;       // persistent ids
  std::vector<std::int32_t> clump;     // clump key (any value shared by a clump's members), −1 free
  std::vector<double> local_shear;     // 1/s (NaN = unknown: treated as 0)
  // Touching pairs (overlap ≥ 0) and every bonded pair (a bond may hold across a gap),
  // each once, by positions in the arrays above.
  struct Pair {
    std::uint32_t a = 0, b = 0;
    bool bonded = false;
    bool touching = true;
  };
  std::vector<Pair> pairs;

  std::size_t size() const { return id.size(); }
};

struct TopologyPlan {
  std::vector<dem::IdPair> delete_bonds;               // apply first
  std::vector<std::vector<std::uint32_t>> merges;      // then: each a set of ids → one clump
  std::vector<dem::IdPair> create_bonds;               // then
  kinetics::DiscreteCounts before;    // counted from the view
  kinetics::DiscreteCounts achieved;  // after the plan
  long clumped_excess = 0;            // clumped particles above the target (never split)
  long unmet_flocculated = 0;         // target − achieved flocculated (+: too few could be bonded)
  std::size_t bonds_for_new_contacts = 0;  // rule 0: of create_bonds
  std::size_t dispersed_by_rule = 0;       // rule 2: particles that lost all bonds
  std::size_t flocculated_by_rule = 0;     // rule 3: particles that gained their first bond
  std::size_t new_clumped = 0;             // rule 1
};

// The class of each view particle as the DEM derives it (clump → clumped, a bond → flocculated).
std::vector<dem::ParticleClass> classes_of(const TopologyView& view);
kinetics::DiscreteCounts count_classes(std::span<const dem::ParticleClass> classes);

// target must sum to view.size() (std::invalid_argument otherwise, or for pairs out of range).
TopologyPlan plan_topology(const TopologyView& view, const kinetics::DiscreteCounts& target,
                           std::uint64_t seed);

}  // namespace thixodem::coupling
