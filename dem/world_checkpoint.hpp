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
// Whoever adds a member to World that a step reads must add it here too, and one line to
// describe_world_checkpoint below (the checkpoint file's writer and reader, io/dem_checkpoint.cpp,
// both walk that description; a wall set's state is one line in describe_wall_set_state, which
// World::checkpoint and World::restore copy along as well): the restart tests compare against
// uninterrupted runs and catch what those scenes exercise.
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
#include "dem/wall_state.hpp"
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

// ---- the fields, described once ------------------------------------------------------------
// A checkpoint written to a file and read back goes through the same list of fields, so the
// writer and the reader cannot drift apart, and adding a field is one line. A field is given to
// the visitor `f` as f.field(name, value) or f.field(name, value, rows); the name is the one in
// the file (unit suffix included), `value` a reference into the checkpoint (const when writing).
// The visitor decides the storage from the type: numbers, flags and short texts as attributes;
// Vec3, Matrix3d and ContactParams as small datasets; std::vector<T> (T = double, Vec3, an
// integer or an enum over one) as a dataset of one row per element. `rows` says which count an
// array's length must equal (the reader checks it; the first array of a kind sets the count).
// f.group(name, body) puts the fields that `body` gives into a sub-group; f.each(name,
// vector, body) one numbered sub-group per element (000000, 000001, ...).
enum class CheckpointRows : std::uint8_t {
  any,                 // no constraint
  particles,           // N, the particle count
  particles_plus_one,  // N + 1 (CSR offsets)
  pairs,               // the pair list's entry count
  wall_contacts,       // the wall list's entry count
};

// The state of one wall set that the step reads, each field once: its name in the file, where
// it lives in WallSetCheckpoint and where in the engine's WallSetState. World::checkpoint and
// World::restore copy along this list; the file writer and reader walk it. `f` is called as
// f(name, &WallSetCheckpoint::member, &WallSetState::member).
template <class F>
void describe_wall_set_state(F&& f) {
  f("law", &WallSetCheckpoint::params, &WallSetState::params);
  f("offset_m", &WallSetCheckpoint::offset, &WallSetState::offset);
  f("angle_rad", &WallSetCheckpoint::angle, &WallSetState::angle);
  f("R", &WallSetCheckpoint::R, &WallSetState::R);
  f("velocity_m_s", &WallSetCheckpoint::velocity, &WallSetState::velocity);
  f("omega_rad_s", &WallSetCheckpoint::omega, &WallSetState::omega);
  f("omega_vec_rad_s", &WallSetCheckpoint::omega_vec, &WallSetState::omega_vec);
  f("omega_override", &WallSetCheckpoint::omega_override, &WallSetState::omega_override);
  f("omega_override_value", &WallSetCheckpoint::omega_override_value, &WallSetState::omega_override_value);
  f("velocity_override", &WallSetCheckpoint::velocity_override, &WallSetState::velocity_override);
  f("velocity_override_value", &WallSetCheckpoint::velocity_override_value,
    &WallSetState::velocity_override_value);
  f("offset_at_build_m", &WallSetCheckpoint::offset_at_build, &WallSetState::offset_at_build);
  f("angle_at_build_rad", &WallSetCheckpoint::angle_at_build, &WallSetState::angle_at_build);
  f("force_N", &WallSetCheckpoint::force, &WallSetState::force);
  f("torque_Nm", &WallSetCheckpoint::torque, &WallSetState::torque);
  f("power_W", &WallSetCheckpoint::power, &WallSetState::power);
  f("work_J", &WallSetCheckpoint::work, &WallSetState::work);
  f("contacts", &WallSetCheckpoint::contacts, &WallSetState::contacts);
}

// Every field of a WorldCheckpoint (C = WorldCheckpoint, or const WorldCheckpoint to write).
template <class C, class F>
void describe_world_checkpoint(C& c, F& f) {
  using R = CheckpointRows;
  f.field("step", c.step);
  f.field("t_s", c.t_s);
  f.field("last_reorder_step", c.last_reorder_step);
  f.field("rebuilds", c.rebuilds);
  f.field("reorders", c.reorders);
  f.field("rebuild_requested", c.rebuild_requested);
  f.field("threads", c.threads);
  f.field("skin_m", c.skin_m);
  f.field("grid_cell_m", c.grid_cell_m);
  f.field("grid_lo_m", c.grid_lo);
  f.field("grid_hi_m", c.grid_hi);
  f.field("dt_s", c.time_step.dt_s);
  f.field("dt_crit_s", c.time_step.dt_crit_s);
  f.field("dt_ratio", c.time_step.ratio);
  f.field("dt_automatic", c.time_step.automatic);
  f.field("dt_limited_by", c.time_step.limited_by);
  f.field("particle_particle_law", c.particle_particle);
  f.field("particle_wall_law", c.particle_wall);
  f.field("pass_begin", c.pass_begin);
  f.group("particles", [&] {
    f.field("x_m", c.particles.x, R::particles);
    f.field("v_m_s", c.particles.v, R::particles);
    f.field("omega_rad_s", c.particles.omega, R::particles);
    f.field("force_N", c.particles.force, R::particles);
    f.field("torque_Nm", c.particles.torque, R::particles);
    f.field("radius_m", c.particles.radius, R::particles);
    f.field("density_kg_m3", c.particles.density, R::particles);
    f.field("mass_kg", c.particles.mass, R::particles);
    f.field("inv_mass_per_kg", c.particles.inv_mass, R::particles);
    f.field("inv_inertia_per_kg_m2", c.particles.inv_inertia, R::particles);
    f.field("id", c.particles.id, R::particles);
    f.field("class_id", c.particles.class_id, R::particles);
    f.field("clump", c.particles.clump, R::particles);
    f.field("x_at_build_m", c.x_at_build, R::particles);
    f.field("index_of_id", c.index_of_id, R::particles);
  });
  f.group("pairs", [&] {
    f.field("offset", c.pairs.offset, R::particles_plus_one);
    f.field("j", c.pairs.j, R::pairs);
    f.field("state", c.pairs.state, R::pairs);
    f.field("touching", c.pairs.touching, R::pairs);
    f.field("xi_m", c.pairs.xi, R::pairs);
    f.field("roll_Nm", c.pairs.roll, R::pairs);
    f.field("law_slot", c.pairs.law_slot, R::pairs);
    f.field("sqrt_m_eff", c.pairs.sqrt_m_eff, R::pairs);
    f.field("max_per_particle", c.pairs.max_per_particle);
    f.field("special", c.pairs.special);
  });
  f.group("wall_contacts", [&] {
    f.field("offset", c.wall_contacts.offset, R::particles_plus_one);
    f.field("element", c.wall_contacts.element, R::wall_contacts);
    f.field("touching", c.wall_contacts.touching, R::wall_contacts);
    f.field("xi_m", c.wall_contacts.xi, R::wall_contacts);
    f.field("roll_Nm", c.wall_contacts.roll, R::wall_contacts);
  });
  f.each("walls", c.walls, [&](auto& wall) {
    f.field("name", wall.name);
    f.field("elements", wall.elements);
    describe_wall_set_state([&](const char* name, auto member, auto /*engine_member*/) {
      f.field(name, wall.*member);
    });
  });
}

}  // namespace thixodem::dem
