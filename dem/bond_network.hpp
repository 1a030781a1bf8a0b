#pragma once
// The parallel-bond network inside the engine: the bonds of the physically flocculated
// particles (paper §2.1, Fig. 1(b)) as the world's BondedLaw (dem/bonded_law.hpp,
// World::set_bonded_law).
//
// What it owns: every intact bond (dem/parallel_bond.hpp's BondState, i and j = CURRENT particle
// indices, remapped in on_reorder), the one BondLaw they share (Eqs 16-17 change it at every
// macro step), the per-thread break queues, the log of every bond that ended and the tally of
// the breaks by strength since the coupling last took it (take_stress_breaks).
//
// How it takes part in a step (dem/step_extension.hpp; docs/BONDS_CLUMPS.md §7.1 gives the order):
//   contact pass — begin_contact_pass() first does the after-rebuild bookkeeping — bonds whose
//                 two particles are now in one clump end as "absorbed into clump", bonds whose
//                 pair fell out of the pair list (World::lost_pairs(); the list keeps bonded
//                 pairs at any distance, so this no longer happens in the engine) end as
//                 "separated beyond list reach", and the bonds are re-sorted into the list's
//                 entry order (sequential access in the pass) — then hands the engine its
//                 range kernel with BondPassPolicy inlined: each range of the pass updates the
//                 bonds of its pairs from the geometry it has already computed and scatters
//                 their loads with its own (one pass over memory, no range writing another
//                 range's buffer). Bonds that meet σ ≥ σ_c or τ ≥ τ_c after their update are
//                 queued per range (no topology change in the pass).
//   end_of_step — the queued breaks, merged and sorted by slot (independent of the thread
//                 count), are applied: log entry, pair back to PairState::dispersed (it keeps
//                 colliding through the viscous damping contact), bond removed from storage.
// The contact pass gives a bonded pair the viscous contact while it touches (PFC 2004: the bond
// acts in parallel with the contact springs), so the bond law only adds the bond's own loads.
//
// Particle classes are the world's: it derives them from the marked pairs (World::class_of_id:
// a bonded entry makes a free particle flocculated), so the network never writes a class.
//
// Time step: creating bonds and changing their stiffness re-check the world's critical step
// (World::recheck_time_step): an automatic Δt follows it, a fixed Δt now above it is refused
// (SetupError) and the operation is undone.
//
// The pair list is the map pair → bond: a bonded pair's list entry carries PairState::bonded
// and law_slot = the bond's index in bonds() (World::set_pair_state). Every mutation here keeps
// the two in step.
#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "dem/bonded_law.hpp"
#include "dem/pair_laws.hpp"
#include "dem/parallel_bond.hpp"
#include "dem/step_extension.hpp"
#include "dem/vec3.hpp"

namespace thixodem::dem {

class World;

// A pair of particles named by persistent ids (order free).
struct IdPair {
  std::uint32_t id_i = 0;
  std::uint32_t id_j = 0;
};

// Why a bond ended. The first three are BreakMode's values (the strength criteria).
enum class BondEnd : std::uint8_t {
  tensile = 1,              // σ ≥ σ_c
  shear = 2,                // τ ≥ τ_c
  tensile_and_shear = 3,    // both in the same step
  separated = 4,            // the pair fell out of the neighbour list (docs/BONDS_CLUMPS.md §7.4)
  absorbed_into_clump = 5,  // both particles became members of one rigid clump
  deleted = 6,              // removed by delete_bonds (the coupling layer)
};
std::string_view to_string(BondEnd cause) noexcept;

// One line of the break log: the bond's last state, taken before its loads were cleared.
struct BondEndRecord {
  double t_s = 0.0;  // time of the configuration in which the bond ended
  std::uint32_t id_i = 0, id_j = 0;  // persistent ids; the bond's n pointed from i to j
  BondEnd cause = BondEnd::tensile;
  double sigma_ratio = 0.0;  // σ/σ_c at the end (Potyondy & Cundall Eq 9)
  double tau_ratio = 0.0;    // τ/τ_c
  double F_n = 0.0;          // N (> 0 compressive)
  double F_s = 0.0;          // |F_s|, N
  double M_n = 0.0;          // twisting moment, N·m
  double M_s = 0.0;          // |M_s|, N·m
  double created_s = 0.0;
  Vec3 point = Vec3::Zero();  // contact point (middle of the gap), m

  bool operator==(const BondEndRecord&) const = default;
};

// Causes that are the bond's strength (σ ≥ σ_c, τ ≥ τ_c), not a topology operation.
constexpr bool is_stress_break(BondEnd cause) noexcept {
  return cause == BondEnd::tensile || cause == BondEnd::shear || cause == BondEnd::tensile_and_shear;
}

// The breaks by strength since the tally was last taken, for the coupling's macro step: how
// many bonds the DEM broke (σ ≥ σ_c or τ ≥ τ_c) and which particles those breaks left holding
// no bond (free particles: now dispersed), by persistent id, ascending, each once. Deletions,
// absorptions into a clump and separations are not in it (the coupling's own operations, or
// topology). docs/BONDS_CLUMPS.md §7.5 says how the coupling uses it: the classes it plans from
// are the world's current ones, which already show these dispersals.
struct StressBreaks {
  std::size_t bonds = 0;
  std::vector<std::uint32_t> dispersed_ids;
};

enum class BondRefusal : std::uint8_t {
  unknown_particle,  // an id the world does not have
  same_particle,
  same_clump,        // members of one clump do not interact (they are rigidly joined already)
  already_bonded,
  not_listed,        // the pair is not in the neighbour list: not within r_i + r_j + skin
};
std::string_view to_string(BondRefusal why) noexcept;

struct RefusedPair {
  IdPair pair;
  BondRefusal why = BondRefusal::not_listed;
};

struct BondCreation {
  std::size_t created = 0;
  std::vector<RefusedPair> refused;
};

struct BondDeletion {
  std::size_t deleted = 0;
  std::size_t not_bonded = 0;  // requested pairs that had no bond
};

// Everything needed to rebuild the network exactly (io/bonds_clumps_h5.hpp writes it): bonds in
// storage order with i, j as PERSISTENT ids, the law, and the log.
struct BondNetworkCheckpoint {
  BondLaw law;
  std::vector<BondState> bonds;
  std::vector<BondEndRecord> log;
};

// The break test in the contact pass: bond_break_mode(b, law) != none without a square root or
// a division (dem/parallel_bond.hpp's form still takes |M_s| and |F_s|, whose two roots were a
// noticeable share of the pass, bench/RESULTS.md "Figures behind the code's design"):
//   σ ≥ σ_c ⟺ 4|M_s| ≥ X = (σ_c A + F_n) R̄,  τ ≥ τ_c ⟺ |F_s| R̄ ≥ Y = τ_c A R̄ − 2|M_n|,
// each true when its right side is ≤ 0, else compared squared. The two forms agree except
// within rounding of the threshold; end_of_step applies a queued break only if
// bond_break_mode confirms it (a bond left then is tested again the next step).
THIXODEM_BOND_INLINE bool bond_meets_strength(const BondState& b, const BondLaw& law) noexcept {
  const double R = b.radius;
  const double X = (law.sigma_c * b.area + b.F_n) * R;
  const double Y = law.tau_c * b.area * R - 2.0 * std::abs(b.M_n);
  const bool tensile = X <= 0.0 || 16.0 * b.M_s.squaredNorm() >= X * X;
  const bool shear = Y <= 0.0 || b.F_s.squaredNorm() * (R * R) >= Y * Y;
  return tensile || shear;
}

// The bond law as the contact pass's bonded-pair policy (dem/pair_laws.hpp): the engine
// evaluates each bond inside its own pair loop, where the geometry, the kinematics and the
// force scatter are already computed (docs/BONDS_CLUMPS.md §7.3). Set up by
// BondNetwork::begin_contact_pass() each step. The pass's pair (its owner first) may be the
// bond's pair in the other orientation: the kinematics are then mirrored into the bond's frame
// and the loads mirrored back.
struct BondPassPolicy {
  static constexpr bool active = true;
  BondState* bonds = nullptr;
  BondLaw law;
  std::vector<std::uint32_t>* queues = nullptr;  // one per force buffer

  THIXODEM_BOND_INLINE void apply(std::int32_t law_slot, const PairKinematics& k, int buffer,
                                  PairLoad& out) const {
    BondState& b = bonds[law_slot];
    if (b.i == k.i) {
      const BondLoad l = step_bond(b, law, {k.n, k.v_rel, k.omega_i, k.omega_j, k.arm_i, k.arm_j, k.dt});
      out.force_j += l.force_j;
      out.torque_i += l.torque_i;
      out.torque_j += l.torque_j;
    } else {  // the bond's i is the pass's j: n and v_rel change sign, the ends swap
      const BondLoad l =
          step_bond(b, law, {-k.n, -k.v_rel, k.omega_j, k.omega_i, k.arm_j, k.arm_i, k.dt});
      out.force_j -= l.force_j;
      out.torque_i += l.torque_j;
      out.torque_j += l.torque_i;
    }
    if (bond_meets_strength(b, law)) queues[buffer].push_back(static_cast<std::uint32_t>(law_slot));
  }
};

class BondNetwork final : public BondedLaw {
 public:
  // Throws std::invalid_argument for a bad law (check_bond_law).
  explicit BondNetwork(const BondLaw& law);

  // ---- operations of the coupling layer (between steps, after World::initialize) ----
  // Bonds the given pairs, stress-free at their current configuration (a pair with a small gap
  // is allowed while it is listed: the bond then sits at the middle of the gap); the world then
  // counts each bonded particle that is not clumped as flocculated. Refused pairs are returned
  // with the reason; the others are bonded in the order given.
  BondCreation create_bonds(World& world, std::span<const IdPair> pairs);
  // Then World::recheck_time_step(): an automatic Δt follows the new critical step; if the
  // world's fixed Δt is above it, the bonds just created are removed again (no log entry; the
  // pairs unmarked, so the classes are as before) and the SetupError is rethrown — nothing
  // changed.
  // Removes the bonds of the given pairs (logged with cause `deleted`).
  BondDeletion delete_bonds(World& world, std::span<const IdPair> pairs);
  // Eqs 16-17: new k_n, k_s (N/m) for every bond; stored loads kept unless asked
  // (dem/parallel_bond.hpp set_bond_stiffness). Throws std::invalid_argument for a bad
  // stiffness; then World::recheck_time_step() as for create_bonds: SetupError (and nothing
  // changed) when the world's fixed Δt would be above the new critical step.
  void set_bond_stiffness(World& world, double k_n, double k_s,
                          StoredLoadPolicy policy = StoredLoadPolicy::keep);
  // Strengths may change too (a law per kinetics state); stiffness through the call above.
  void set_bond_strength(double sigma_c_Pa, double tau_c_Pa);

  // ---- state ----
  const BondLaw& law() const { return law_; }
  std::span<const BondState> bonds() const { return bonds_; }  // i, j = current indices
  std::size_t size() const { return bonds_.size(); }
  const std::vector<BondEndRecord>& break_log() const { return log_; }
  // Whether every bond that ends is logged (default: yes). A coupled run turns it off: its own
  // series counts the ends per macro step, and a log of each would grow by the tens of
  // thousands of bonds its planner re-makes every macro step (into every checkpoint and
  // snapshot). The stress-break tally below is kept either way.
  void set_break_log(bool keep) { keep_log_ = keep; }
  bool keeps_break_log() const { return keep_log_; }
  // The breaks by strength since the last take_stress_breaks() (or restore); take returns the
  // tally and starts a new one. Not in the checkpoint: the coupling takes it every macro step.
  const StressBreaks& stress_breaks() const { return stress_breaks_; }
  StressBreaks take_stress_breaks();
  // Index of the bond between two particles (persistent ids), or −1.
  std::int64_t find(const World& world, std::uint32_t id_i, std::uint32_t id_j) const;
  // Intact bonds of the particle at current index `index`.
  std::uint32_t bond_count(std::size_t index) const {
    return index < bond_count_.size() ? bond_count_[index] : 0U;
  }
  double elastic_energy() const;  // Σ bond_elastic_energy, J
  double elastic_energy(const World& /*world*/) const override { return elastic_energy(); }
  // Smallest critical step of the bonded pairs with the contact springs in parallel, s (∞ when
  // there is no bond). World::initialize and World::recheck_time_step ask it (create_bonds and
  // set_bond_stiffness call the latter).
  double critical_time_step(const World& world) const override;
  // The same for the current bonds with stiffness k_n, k_s (N/m) instead of the law's: what
  // set_bond_stiffness would lead to (e.g. to lower a fixed Δt first).
  double critical_time_step_with(const World& world, double k_n, double k_s) const;
  double time_step_ratio(const World& world) const;  // dt / critical_time_step

  // ---- BondedLaw: evaluation inside the engine's contact pass ----
  // The after-rebuild bookkeeping, then the pass's kernel with BondPassPolicy (`buffers` = the
  // pass's force buffers, one break queue each); no kernel when there is no bond.
  BondedPass begin_contact_pass(World& world, int buffers) override;

  // ---- checkpoint ----
  BondNetworkCheckpoint checkpoint(const World& world) const;
  // Replaces the whole state (the world must hold the same particles, e.g. restored from its
  // own checkpoint); re-marks the bonded pairs in the pair list (the world derives the classes).
  // Throws std::invalid_argument when a bond's pair is unknown or not listed.
  void restore(World& world, const BondNetworkCheckpoint& c);

  // ---- StepExtension ----
  void on_reorder(std::span<const std::uint32_t> old_index) override;
  void end_of_step(World& world) override;

 private:
  void ensure_sized(const World& world);
  void bookkeeping(World& world);  // after_rebuild once per rebuild
  void after_rebuild(World& world);
  void resort(World& world);
  void recheck_or_undo_creation(World& world, std::size_t first_new);
  // Ends the bonds at the given slots (sorted ascending, unique): log, pair state, storage.
  void end_bonds(World& world, std::span<const std::uint32_t> slots, std::span<const BondEnd> causes);

  BondLaw law_;
  std::vector<BondState> bonds_;
  std::vector<std::uint32_t> bond_count_;                 // per current particle index
  std::vector<std::vector<std::uint32_t>> queue_;         // per force buffer: slots to break
  std::vector<BondEndRecord> log_;
  bool keep_log_ = true;
  StressBreaks stress_breaks_;
  std::vector<std::uint32_t> scratch_slots_;
  std::vector<BondEnd> scratch_causes_;
  BondPassPolicy policy_;           // the contact pass's view of this step (begin_contact_pass)
  std::uint64_t seen_rebuild_ = 0;  // World::rebuild_count() already handled
};

// Upper bound of the highest angular frequency of a bonded pair whose contact springs (k_c_n,
// k_c_s, N/m) act in parallel with the bond (dem/parallel_bond.hpp bond_max_angular_frequency
// with the contact added to the normal and the shear-plus-rolling block), rad/s.
double bonded_pair_max_angular_frequency(const BondState& b, const BondLaw& law, double k_c_n,
                                         double k_c_s, double m_i, double m_j, double I_i,
                                         double I_j, double arm_i, double arm_j);

}  // namespace thixodem::dem
