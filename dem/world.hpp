#pragma once
// The DEM world: particles, walls, the contact lists, and the time loop (the "driver" of
// MercuryDPM's split: species = dem/contact_params.hpp + dem/contact_law_viscous.hpp,
// particles = dem/particles.hpp, walls = dem/walls.hpp, search = dem/neighbor_grid.hpp).
//
// Life cycle:  World w(config, pp, pw);  w.add_particle(...) / w.add_wall_set(...) ...;
//              w.initialize();   // validates (SetupError), chooses Δt, builds lists
//              w.advance(steps); // or step() one at a time; diagnostics between steps
//
// Threads: OpenMP over contiguous particle ranges (config.threads, 0 = OMP default;
// dem/thread_ranges.hpp). The contact pass uses a half neighbour list with one force buffer per
// range reduced in range order, so runs differ between thread counts only by the order of
// floating-point sums (rounding), and a run with the default cost balance (config.balance) is
// bit-identical for a fixed thread count; the measured balance moves the ranges after the
// threads' timings, so its repeats agree to rounding (docs/DEM.md §5).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dem/contact_law_viscous.hpp"
#include "dem/contact_params.hpp"
#include "dem/errors.hpp"
#include "dem/neighbor_grid.hpp"
#include "dem/pair_list.hpp"
#include "dem/particles.hpp"
#include "dem/step_extension.hpp"
#include "dem/thread_ranges.hpp"
#include "dem/timestep.hpp"
#include "dem/wall_state.hpp"
#include "dem/walls.hpp"

namespace thixodem::dem {

struct WorldConfig {
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);  // m/s²
  double dt_s = 0.0;       // requested step; 0 = dt_safety × critical step
  double dt_safety = 0.2;  // fraction of the critical step used when dt_s = 0
  double skin_m = 0.0;     // Verlet skin; 0 = half the smallest radius
  // renumber in cell order at most this often (and, with several threads, at the second
  // rebuild too: the first one has no lists to find the ranges' edges by, docs/DEM.md §5)
  std::uint64_t reorder_interval_steps = 1000;
  int threads = 0;                              // 0 = omp_get_max_threads()
  // How the particles are split between the threads (the contiguous ranges of every sweep,
  // dem/thread_ranges.hpp): by the contact pass's cost (the default: a run is then a pure
  // function of its input for a given thread count, repeats and restarts bit for bit), or
  // measured — every balance_interval_steps each range's share follows its measured speed
  // (cores that are not equally fast, as the virtual CPUs of a shared host often are: faster
  // there, but the summation order then depends on the timings, so repeats agree only to
  // rounding). One thread: no ranges to balance.
  RangeBalance balance = RangeBalance::cost;
  std::uint64_t balance_interval_steps = 100;
  double balance_min_move = 0.002;  // new shares that move none by this much keep the partition
  double overlap_tolerance = 1e-3;  // initial overlap allowed, as a fraction of the smaller radius
  std::optional<Vec3> domain_min;   // box of the cell grid; default: walls + particles + margin
  std::optional<Vec3> domain_max;
  bool refuse_unstable_dt = true;   // false only to probe the stability limit in tests
};

struct TimeStepInfo {
  double dt_s = 0.0;
  double dt_crit_s = 0.0;
  double ratio = 0.0;  // dt / dt_crit
  bool automatic = false;
  std::string limited_by;
};

// Contacts at the current state (computed on demand from the lists' touching flags and the
// positions: O(list entries), so the hot loop carries no bookkeeping for it).
struct ContactStats {
  std::uint64_t particle_particle = 0;
  std::uint64_t particle_wall = 0;
  double max_overlap_ratio = 0.0;  // max δ / min(r_i, r_j) (walls: δ / r)
};

struct EnergyReport {
  double kinetic_translational = 0.0;  // Σ ½ m v², J
  double kinetic_rotational = 0.0;     // Σ ½ I ω², J
  double gravitational = 0.0;          // −Σ m g·x, J (zero at the origin)
  double elastic = 0.0;                // Σ contacts ½ k_n δ² + ½ k_s |ξ|² + ½ |M_r|²/k_r, J
  double elastic_extensions = 0.0;     // Σ extensions' springs (parallel bonds), J
  double total() const {
    return kinetic_translational + kinetic_rotational + gravitational + elastic + elastic_extensions;
  }
};

// Wall-clock seconds spent in each part of the step since initialize() (LAMMPS's timing
// breakdown): where a run's time goes and what a thread count changes. Four clock reads per
// step, negligible against a step.
struct PhaseTimes {
  double integrate_s = 0.0;   // half-kicks, drift, the reduction of the thread buffers, NaN check
  double neighbor_s = 0.0;    // list rebuilds: binning, renumbering, new lists
  double contact_s = 0.0;     // the contact pass: particle–particle and particle–wall contacts
  double extensions_s = 0.0;  // step extensions (bonds, clumps)
  double stepping_s = 0.0;    // everything in step()/advance(), the above included
  double other_s() const {    // wall motion, bookkeeping
    return stepping_s - integrate_s - neighbor_s - contact_s - extensions_s;
  }
};

// A touching particle pair, as the coupling layer sees it.
struct ContactInfo {
  std::uint32_t i = 0, j = 0;        // current indices: list owner i, partner j (n from i to j)
  std::uint32_t id_i = 0, id_j = 0;  // persistent ids
  PairState state = PairState::dispersed;
  std::int32_t law_slot = -1;
  double overlap = 0.0;          // δ, m
  Vec3 normal = Vec3::Zero();    // unit, i → j
  Vec3 point = Vec3::Zero();     // contact point, m
  double spring_normal = 0.0;    // k_n δ, N (elastic part of the normal force)
  Vec3 spring_tangential = Vec3::Zero();  // −k_s ξ on j, N
};

struct WallContactInfo {
  std::uint32_t particle = 0, id = 0;
  std::uint32_t wall_set = 0, element = 0;
  double overlap = 0.0;
  Vec3 normal = Vec3::Zero();  // wall → particle
  Vec3 point = Vec3::Zero();
};

struct WorldCheckpoint;  // dem/world_checkpoint.hpp
class BondedLaw;        // dem/bonded_law.hpp

class World {
 public:
  World(WorldConfig config, ContactParams particle_particle, ContactParams particle_wall);

  // ---- building (before initialize) ----
  std::size_t add_particle(const Vec3& x, double radius, double density,
                           const Vec3& v = Vec3::Zero(), const Vec3& omega = Vec3::Zero());
  std::size_t add_wall_set(WallSet set);
  void add_extension(StepExtension* extension);  // not owned; must outlive the world's use
  void add_extension(BondedLaw* law) = delete;  // a bonded law: set_bonded_law
  // The law of the bonded pairs (not owned): the contact pass evaluates it for every bonded
  // list entry (dem/bonded_law.hpp), and it takes part in the step as an extension too, its
  // hooks in the order of registration. One at most: a later call puts the new law in the old
  // one's place (its hooks too: same position), nullptr removes it. Between steps.
  void set_bonded_law(BondedLaw* law);
  BondedLaw* bonded_law() const { return bonded_law_; }
  // Validates everything (SetupError with a clear message), chooses and checks Δt, sets up the
  // grid, renumbers particles in Morton order of the cells, builds the lists and evaluates the
  // forces at t = 0.
  void initialize();
  bool initialized() const { return initialized_; }

  // ---- time loop ----
  void step();
  // `steps` steps; without extensions the end of one step and the start of the next run as one
  // sweep (bit-identical to calling step() `steps` times, one pass over memory fewer).
  void advance(std::uint64_t steps);

  // ---- state ----
  double time_s() const { return t_; }
  std::uint64_t step_count() const { return step_; }
  double dt_s() const { return dt_.dt_s; }
  const TimeStepInfo& time_step() const { return dt_; }
  const WorldConfig& config() const { return config_; }
  double skin_m() const { return skin_; }
  int threads() const { return threads_; }
  // the threads' shares of the contact pass cost (equal, or as the measured balance set them)
  const std::vector<double>& range_shares() const { return ranges_.shares(); }
  // the threads' particle ranges (every sweep): range r is [pass_ranges()[r], pass_ranges()[r + 1])
  std::span<const std::uint32_t> pass_ranges() const { return ranges_.bounds(); }
  std::uint64_t rebalance_count() const { return ranges_.rebalances(); }
  const ContactParams& particle_params() const { return pp_; }
  const ContactParams& wall_params() const { return pw_; }
  const Particles& particles() const { return p_; }
  Particles& particles() { return p_; }  // extensions write member states through this
  std::size_t wall_set_count() const { return wall_defs_.size(); }
  const WallSet& wall_set(std::size_t k) const { return wall_defs_.at(k); }
  const WallSetState& wall_state(std::size_t k) const { return wall_state_.at(k); }
  std::optional<std::size_t> find_wall_set(const std::string& name) const;
  const PairList& pair_list() const { return pairs_; }
  const WallContactList& wall_list() const { return wall_contacts_; }
  const std::vector<WallElementWorld>& wall_elements() const { return elements_; }
  ContactStats contact_stats() const;
  EnergyReport energies() const;
  double wall_work() const;  // J done by all walls on the particles since t = 0
  std::uint64_t rebuild_count() const { return rebuilds_; }
  std::uint64_t reorder_count() const { return reorders_; }
  const PhaseTimes& phase_times() const { return times_; }
  const CellGrid& grid() const { return grid_; }

  // ---- the particle class (Particles::class_id): derived from the topology ----
  // The world is the one writer of the class, and derives it from what holds the particle:
  //   clump index ≥ 0                                  → clumped,
  //   else at least one bonded entry in the pair list  → flocculated,
  //   else                                             → dispersed.
  // The operations that change the topology keep it current: set_clump, set_pair_state, list
  // rebuilds and renumberings, restore. A bond that ends (its strength, a deletion, a merge)
  // therefore changes the class at once and once; nothing else writes it
  // (docs/BONDS_CLUMPS.md §7.2).
  ParticleClass class_of_id(std::uint32_t id) const {
    return static_cast<ParticleClass>(p_.class_id[index_of(id)]);
  }
  std::int32_t clump_of_id(std::uint32_t id) const { return p_.clump[index_of(id)]; }

  // ---- the coupling layer's operations: persistent ids ----
  // Particles are renumbered at rebuilds, so the coupling names them by persistent id
  // (Particles::id); bonds (BondNetwork) and merges (ClumpSystem) take ids too.
  std::uint32_t index_of(std::uint32_t id) const { return index_of_id_.at(id); }
  // State of the listed pair of particles id_i, id_j (any order); dispersed when not listed.
  PairState pair_state_of_ids(std::uint32_t id_i, std::uint32_t id_j) const {
    return pair_state(index_of(id_i), index_of(id_j));
  }

  // ---- the operations of extensions (bonds, clumps): current indices, between renumberings ----
  // Puts a particle into clump `clump` (−1 = free) and derives its class. Pairs inside one
  // clump are dropped from the lists at the next rebuild (requested here); members are moved by
  // an extension.
  void set_clump(std::size_t index, std::int32_t clump);
  // State of the listed pair (i, j) (any order); dispersed when the pair is not listed.
  PairState pair_state(std::size_t i, std::size_t j) const;
  std::int32_t pair_law_slot(std::size_t i, std::size_t j) const;
  // Sets the state (and law slot) of the listed pair and derives the two particles' classes;
  // false when (i, j) is not in the list (then they are not within reach and cannot be bonded).
  bool set_pair_state(std::size_t i, std::size_t j, PairState state, std::int32_t law_slot = -1);
  // Touching pairs now, plus pairs in a non-dispersed state (a bond holds across a gap).
  std::vector<ContactInfo> contacts() const;
  std::vector<WallContactInfo> wall_contacts() const;  // touching particle–wall pairs, now
  const std::vector<LostPair>& lost_pairs() const { return lost_; }  // at the last rebuild
  void request_rebuild() { rebuild_requested_ = true; }
  // Replace the particle–particle and the default particle–wall laws from the next step on
  // (contact histories are kept; wall sets with their own law keep it). An automatic Δt follows
  // the new critical step; SetupError (nothing changed) if a law is invalid or a fixed Δt would
  // be above the new critical step.
  void set_contact_params(const ContactParams& particle_particle, const ContactParams& particle_wall);
  // Change Δt from the next step on, fixed from then on (SetupError above the critical step).
  void set_time_step(double dt_s);
  // Change the fraction of the critical step an automatic Δt uses (WorldConfig::dt_safety).
  void set_dt_safety(double fraction);
  double dt_safety() const { return config_.dt_safety; }
  // Re-evaluate the critical step after an extension changed its springs (Eqs 16–17 stiffen the
  // bonds at each macro step): an automatic Δt follows it (safety × critical); a fixed Δt that is
  // now above it raises SetupError and the world keeps its previous step information.
  void recheck_time_step();
  // Replace a wall set's prescribed motion from now on (the angle keeps accumulating).
  void set_wall_angular_speed(std::size_t set, double omega_rad_s);
  void set_wall_velocity(std::size_t set, const Vec3& velocity_m_s);
  // Multi-line description of a particle and its contacts (used by the NaN diagnostic).
  std::string describe_particle(std::size_t index) const;
  // Whether particle `index` is on the allowed side of every wall set that contains particles.
  bool contained(std::size_t index, std::string* which_wall = nullptr) const;

  // ---- checkpoint / restart (dem/world_checkpoint.hpp, world_checkpoint.cpp) ----
  // Everything the next step depends on, between steps (after initialize).
  WorldCheckpoint checkpoint() const;
  // Replaces the state by `c` (initialising first if needed): stepping on is bit-identical to
  // the run that wrote it, for the same thread count (one thread, or the cost balance; a
  // measured balance starts from the stored ranges and then follows the timings). SetupError
  // (nothing changed) when `c` does not fit this world (particle count, radii, wall sets, grid,
  // inconsistent arrays).
  void restore(const WorldCheckpoint& c);

 private:
  void validate() const;
  void choose_time_step();
  void setup_domain();
  void update_walls(double t_begin, double dt);
  void refresh_wall_geometry();
  void rebuild_lists(bool allow_reorder);
  void contact_pass(double dt_increment);
  enum class ReduceSweep { loads_only, kick, kick_and_drift };
  template <ReduceSweep sweep>
  void reduce_sweep();
  void check_finite() const;
  // the class of particle i from its clump and its bonded pair entries (class_of_id's rule)
  void derive_class(std::size_t i);
  // every particle's bonded-entry count from the pair list, then every class
  void derive_classes();
  void first_half_and_drift();
  void middle_of_step();

  WorldConfig config_;
  ContactParams pp_, pw_;
  ViscousCoefficients pp_coeffs_;
  Particles p_;
  std::vector<WallSet> wall_defs_;
  std::vector<WallSetState> wall_state_;
  std::vector<WallElementWorld> elements_;
  std::vector<StepExtension*> extensions_;
  BondedLaw* bonded_law_ = nullptr;  // also in extensions_
  PairList pairs_, pairs_old_;
  WallContactList wall_contacts_, wall_contacts_old_;
  CellGrid grid_;
  BuildScratch scratch_;
  std::vector<LostPair> lost_;
  std::vector<Vec3> x_at_build_;
  std::vector<std::uint32_t> index_of_id_;
  std::vector<std::uint32_t> bonded_entries_;  // per particle: its pair entries in state bonded
  std::size_t bonded_total_ = 0;               // Σ bonded_entries_ (0: nothing to recount)
  bool classes_stale_ = true;  // Particles::class_id not yet derived (initialize, restore)
  ThreadRanges ranges_;  // the threads' particle ranges of every sweep, their ghost lists
  ForceBuffers buffers_;
  struct alignas(64) ThreadScratch {
    double max_disp2 = 0.0;
    bool bad = false;
    std::size_t first_bad_state = static_cast<std::size_t>(-1);  // lowest index, x/v/ω non-finite
    std::size_t first_bad_load = static_cast<std::size_t>(-1);   // lowest index, F/T non-finite
    std::vector<Vec3> wall_force, wall_torque;
    std::vector<double> wall_power;
    std::vector<std::uint32_t> wall_count;
    std::vector<std::uint32_t> candidates, candidate_owner;
    std::vector<double> geometry;
  };
  std::vector<ThreadScratch> thread_;
  TimeStepInfo dt_;
  PhaseTimes times_;
  double skin_ = 0.0;
  int threads_ = 1;
  double t_ = 0.0;
  std::uint64_t step_ = 0;
  std::uint64_t last_reorder_step_ = 0;
  std::uint64_t rebuilds_ = 0, reorders_ = 0;
  double max_disp_ = 0.0;
  bool initialized_ = false;
  bool rebuild_requested_ = false;
};

}  // namespace thixodem::dem
