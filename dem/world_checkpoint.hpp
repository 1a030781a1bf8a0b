#pragma once
// A complete copy of the state a World's next step depends on (World::checkpoint /
// World::restore), so that a long run can stop and continue later BIT-IDENTICALLY: restoring a
// checkpoint into a world built from the same scene and stepping on gives, for the same thread
// count, the very same doubles as the run that was never interrupted (tests/dem_io/
// test_world_checkpoint.cpp compares every particle's x, v, ω bit by bit).
//
// What is in it, and why each piece is needed for bit-identity:
//  * every particle array in the CURRENT index order (the engine renumbers particles for
//    locality; the lists index them, so the order itself is state), including the loads of the
//    last force evaluation (the first half-kick of the next step uses them) and the derived
//    mass / 1/m / 1/I (stored, not recomputed, so nothing depends on recomputing them the same);
//  * both contact lists with every per-contact field: the tangential springs ξ, the touching
//    flags, pair states and law slots are history; offset/j/element fix the summation order of
//    the contact pass; sqrt_m_eff is what the last build computed;
//  * x_at_build (when the next rebuild happens depends on the displacement since the last one),
//    the wall sets' pose and motion state (offset, angle, R, the overrides, the pose at the last
//    build, the loads and the accumulated work);
//  * time, step count, the rebuild / reorder counters and the step of the last reorder (the
//    next renumbering is due reorder_interval_steps after it), a pending rebuild request, the
//    time-step information and the contact laws in force (set_contact_params may have changed
//    them), index_of_id;
//  * the contact pass's particle ranges (pass_begin): they fix which thread buffer sums which
//    load, i.e. the order of the floating-point sums. Restored as they are when the thread count
//    matches; recomputed from the restored lists (the same rule as a rebuild) otherwise, and then
//    the continuation differs from the uninterrupted run by rounding only (as any change of the
//    thread count does). The measured balance's shares and its accumulated timings are not
//    stored: restore derives the shares from the restored ranges and starts a new measurement
//    (timings are not state: a measured run's continuation follows new ones anyway).
// Not in it: the extensions' own state (bonds, clumps: dem/bond_network.hpp and
// dem/clump_system.hpp have their own checkpoints, io/bonds_clumps_h5.hpp writes them; restore
// them AFTER World::restore, which renumbers the particles as the checkpoint has them), scratch
// buffers (empty between steps; the ghost tails of the force buffers are cleared by the pass
// that fills them), timings.
// Whoever adds a member to World that a step reads must add it here too (and to
// io/dem_checkpoint.cpp's file layout): the restart tests compare against uninterrupted runs
// and catch what those scenes exercise.
//
// Restore refuses (SetupError, the reason in words) a checkpoint that does not fit the world:
// another particle count, other radii or densities of the same ids (another packing seed, another
// scene), other wall sets (names, element counts), another skin or cell grid, or arrays whose
// sizes and indices are inconsistent (a damaged file).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dem/contact_params.hpp"
#include "dem/pair_list.hpp"
#include "dem/particles.hpp"
#include "dem/vec3.hpp"
#include "dem/world.hpp"

namespace thixodem::dem {

// One wall set's state (dem/wall_state.hpp WallSetState, less what follows from the definition
// and the pose: axis point, axis, profile origin and axis, rotation extent, coefficients).
struct WallSetCheckpoint {
  std::string name;             // to match the world's set
  std::size_t elements = 0;     // element count of the definition, to match
  ContactParams params;         // the law in force for this set
  Vec3 offset = Vec3::Zero();   // m
  double angle = 0.0;           // rad
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vec3 velocity = Vec3::Zero();  // m/s over the last step
  double omega = 0.0;            // rad/s over the last step
  Vec3 omega_vec = Vec3::Zero();
  bool omega_override = false;
  double omega_override_value = 0.0;
  bool velocity_override = false;
  Vec3 velocity_override_value = Vec3::Zero();
  Vec3 offset_at_build = Vec3::Zero();
  double angle_at_build = 0.0;
  Vec3 force = Vec3::Zero();   // N, on the wall, last contact pass
  Vec3 torque = Vec3::Zero();  // N·m about the axis point
  double power = 0.0;          // W
  double work = 0.0;           // J since t = 0
  std::uint32_t contacts = 0;
};

struct WorldCheckpoint {
  Particles particles;                     // current index order
  PairList pairs;                          // half list with its history
  WallContactList wall_contacts;           // particle–wall candidates with their history
  std::vector<Vec3> x_at_build;            // positions at the last list build, m
  std::vector<std::uint32_t> index_of_id;  // persistent id → current index
  std::vector<std::uint32_t> pass_begin;   // contact-pass particle ranges (threads + 1 entries)
  std::vector<WallSetCheckpoint> walls;    // one per wall set, in the world's order
  ContactParams particle_particle, particle_wall;  // the laws in force
  TimeStepInfo time_step;
  double t_s = 0.0;
  std::uint64_t step = 0;
  std::uint64_t last_reorder_step = 0;
  std::uint64_t rebuilds = 0, reorders = 0;
  bool rebuild_requested = false;
  int threads = 1;         // thread count of the run that wrote it
  double skin_m = 0.0;     // to match
  Vec3 grid_lo = Vec3::Zero(), grid_hi = Vec3::Zero();  // cell grid box, m, to match
  double grid_cell_m = 0.0;

  std::size_t size() const { return particles.size(); }
};

// The first reason why `c` cannot be restored into `world` ("" = it can): the checks of
// World::restore, for callers that want to report without throwing.
std::string checkpoint_mismatch(const World& world, const WorldCheckpoint& c);

}  // namespace thixodem::dem
