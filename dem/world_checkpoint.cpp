// World::checkpoint / World::restore (dem/world_checkpoint.hpp): copy out and copy back every
// piece of state the next step reads, with the checks that a checkpoint fits the world.
#include "dem/world_checkpoint.hpp"

#include <algorithm>
#include <cstdio>

#include "dem/world.hpp"

namespace thixodem::dem {
namespace {
std::string g(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

std::string n(std::size_t k) { return std::to_string(k); }

// "" when every per-particle array of `p` has `count` entries.
std::string particle_arrays_mismatch(const Particles& p, std::size_t count) {
  struct Field {
    const char* name;
    std::size_t size;
  };
  const Field fields[] = {{"v", p.v.size()},           {"omega", p.omega.size()},
                          {"force", p.force.size()},   {"torque", p.torque.size()},
                          {"radius", p.radius.size()}, {"density", p.density.size()},
                          {"mass", p.mass.size()},     {"inv_mass", p.inv_mass.size()},
                          {"inv_inertia", p.inv_inertia.size()}, {"id", p.id.size()},
                          {"class_id", p.class_id.size()},       {"clump", p.clump.size()}};
  for (const Field& f : fields)
    if (f.size != count)
      return std::string("particle array '") + f.name + "' has " + n(f.size) + " entries, not " + n(count);
  return "";
}

// "" when `offset` is a valid CSR offset array over `count` rows and `entries` entries.
std::string offsets_mismatch(const char* what, const std::vector<std::uint32_t>& offset,
                             std::size_t count, std::size_t entries) {
  if (offset.size() != count + 1)
    return std::string(what) + ": offset has " + n(offset.size()) + " entries, not particles + 1 = " + n(count + 1);
  if (offset.front() != 0) return std::string(what) + ": offset[0] is not 0";
  for (std::size_t i = 0; i < count; ++i)
    if (offset[i + 1] < offset[i]) return std::string(what) + ": offset decreases at row " + n(i);
  if (offset.back() != entries)
    return std::string(what) + ": offset ends at " + n(offset.back()) + " but there are " + n(entries) + " entries";
  return "";
}
}  // namespace

std::string checkpoint_mismatch(const World& w, const WorldCheckpoint& c) {
  const Particles& p = w.particles();
  const std::size_t N = p.size();
  if (c.particles.size() != N)
    return "the checkpoint holds " + n(c.particles.size()) + " particles, the world " + n(N);
  if (std::string m = particle_arrays_mismatch(c.particles, N); !m.empty()) return m;
  if (c.walls.size() != w.wall_set_count())
    return "the checkpoint holds " + n(c.walls.size()) + " wall sets, the world " + n(w.wall_set_count());
  for (std::size_t k = 0; k < c.walls.size(); ++k) {
    const WallSet& def = w.wall_set(k);
    if (c.walls[k].name != def.name)
      return "wall set " + n(k) + " is '" + c.walls[k].name + "' in the checkpoint, '" + def.name + "' in the world";
    if (c.walls[k].elements != def.element_count())
      return "wall set '" + def.name + "' has " + n(c.walls[k].elements) + " elements in the checkpoint, " +
             n(def.element_count()) + " in the world";
  }
  // ids: a permutation of 0..N−1, index_of_id its inverse
  if (c.index_of_id.size() != N) return "index_of_id has " + n(c.index_of_id.size()) + " entries, not " + n(N);
  for (std::size_t i = 0; i < N; ++i) {
    const std::uint32_t id = c.particles.id[i];
    if (id >= N || c.index_of_id[id] != i)
      return "particle ids and index_of_id disagree at index " + n(i) + " (id " + n(id) + ")";
  }
  // the same particles: radius and density of every persistent id, bit for bit
  for (std::size_t i = 0; i < N; ++i) {
    const std::uint32_t id = p.id[i];
    const std::size_t k = c.index_of_id[id];
    if (c.particles.radius[k] != p.radius[i] || c.particles.density[k] != p.density[i])
      return "particle " + n(id) + " has radius " + g(c.particles.radius[k]) + " m, density " +
             g(c.particles.density[k]) + " kg/m3 in the checkpoint but " + g(p.radius[i]) + " m, " +
             g(p.density[i]) + " kg/m3 in the world (another packing or scene)";
  }
  if (c.x_at_build.size() != N) return "x_at_build has " + n(c.x_at_build.size()) + " entries, not " + n(N);
  // the same search set-up
  if (c.skin_m != w.skin_m())
    return "the Verlet skin is " + g(c.skin_m) + " m in the checkpoint, " + g(w.skin_m()) + " m in the world";
  const CellGrid& grid = w.grid();
  if (c.grid_lo != grid.lo || c.grid_hi != grid.hi || c.grid_cell_m != grid.cell)
    return "the cell grid differs (checkpoint box (" + g(c.grid_lo.x()) + ", " + g(c.grid_lo.y()) + ", " +
           g(c.grid_lo.z()) + ") .. (" + g(c.grid_hi.x()) + ", " + g(c.grid_hi.y()) + ", " +
           g(c.grid_hi.z()) + ") m, cell " + g(c.grid_cell_m) + " m; world cell " + g(grid.cell) + " m)";
  // the lists
  const PairList& l = c.pairs;
  const std::size_t E = l.j.size();
  if (std::string m = offsets_mismatch("pair list", l.offset, N, E); !m.empty()) return m;
  if (l.state.size() != E || l.touching.size() != E || l.xi.size() != E || l.roll.size() != E || l.law_slot.size() != E ||
      l.sqrt_m_eff.size() != E)
    return "pair list: the per-contact arrays do not all have " + n(E) + " entries";
  std::uint32_t longest = 0;
  for (std::size_t i = 0; i < N; ++i) {
    longest = std::max(longest, l.offset[i + 1] - l.offset[i]);
    for (std::uint32_t e = l.offset[i]; e < l.offset[i + 1]; ++e)
      if (l.j[e] >= N || l.j[e] == i) return "pair list: entry " + n(e) + " names partner " + n(l.j[e]);
  }
  if (l.max_per_particle < longest)
    return "pair list: max_per_particle " + n(l.max_per_particle) + " is below the longest row " + n(longest);
  for (std::size_t e = 0; e < E; ++e)
    if (static_cast<std::uint8_t>(l.state[e]) > static_cast<std::uint8_t>(PairState::same_clump))
      return "pair list: entry " + n(e) + " has an unknown pair state";
  const WallContactList& wl = c.wall_contacts;
  const std::size_t W = wl.element.size();
  if (std::string m = offsets_mismatch("wall list", wl.offset, N, W); !m.empty()) return m;
  if (wl.touching.size() != W || wl.xi.size() != W || wl.roll.size() != W)
    return "wall list: the per-contact arrays do not all have " + n(W) + " entries";
  const std::size_t elements = w.wall_elements().size();
  for (std::size_t e = 0; e < W; ++e)
    if (wl.element[e] >= elements)
      return "wall list: entry " + n(e) + " names element " + n(wl.element[e]) + " of " + n(elements);
  if (!c.pass_begin.empty()) {
    if (c.pass_begin.size() != static_cast<std::size_t>(c.threads) + 1 || c.pass_begin.front() != 0 ||
        c.pass_begin.back() != N)
      return "the contact-pass ranges do not cover the particles for " + n(static_cast<std::size_t>(c.threads)) +
             " threads";
    for (std::size_t r = 1; r < c.pass_begin.size(); ++r)
      if (c.pass_begin[r] < c.pass_begin[r - 1]) return "the contact-pass ranges decrease";
  }
  if (!(c.time_step.dt_s > 0.0)) return "the time step " + g(c.time_step.dt_s) + " s is not > 0";
  return "";
}

WorldCheckpoint World::checkpoint() const {
  if (!initialized_) throw SetupError("checkpoint() before initialize()");
  WorldCheckpoint c;
  c.particles = p_;
  c.pairs = pairs_;
  c.wall_contacts = wall_contacts_;
  c.x_at_build = x_at_build_;
  c.index_of_id = index_of_id_;
  c.pass_begin.assign(ranges_.bounds().begin(), ranges_.bounds().end());
  c.walls.resize(wall_state_.size());
  for (std::size_t k = 0; k < wall_state_.size(); ++k) {
    const WallSetState& s = wall_state_[k];
    WallSetCheckpoint& o = c.walls[k];
    o.name = wall_defs_[k].name;
    o.elements = wall_defs_[k].element_count();
    describe_wall_set_state([&](const char*, auto member, auto engine_member) { o.*member = s.*engine_member; });
  }
  c.particle_particle = pp_;
  c.particle_wall = pw_;
  c.time_step = dt_;
  c.t_s = t_;
  c.step = step_;
  c.last_reorder_step = last_reorder_step_;
  c.rebuilds = rebuilds_;
  c.reorders = reorders_;
  c.rebuild_requested = rebuild_requested_;
  c.threads = threads_;
  c.skin_m = skin_;
  c.grid_lo = grid_.lo;
  c.grid_hi = grid_.hi;
  c.grid_cell_m = grid_.cell;
  return c;
}

void World::restore(const WorldCheckpoint& c) {
  if (!initialized_) initialize();
  if (const std::string why = checkpoint_mismatch(*this, c); !why.empty())
    throw SetupError("checkpoint does not fit this world: " + why);
  check_contact_params(c.particle_particle, "particle-particle contact (checkpoint)");
  if (!wall_defs_.empty()) check_contact_params(c.particle_wall, "particle-wall contact (checkpoint)");
  for (const auto& w : c.walls) check_contact_params(w.params, "wall '" + w.name + "' contact (checkpoint)");

  p_ = c.particles;
  pairs_ = c.pairs;
  wall_contacts_ = c.wall_contacts;
  x_at_build_ = c.x_at_build;
  index_of_id_ = c.index_of_id;
  pp_ = c.particle_particle;
  pw_ = c.particle_wall;
  pp_coeffs_ = viscous_coefficients(pp_);
  for (std::size_t k = 0; k < wall_state_.size(); ++k) {
    const WallSetCheckpoint& o = c.walls[k];
    WallSetState& s = wall_state_[k];
    describe_wall_set_state([&](const char*, auto member, auto engine_member) { s.*engine_member = o.*member; });
    s.coeffs = viscous_coefficients(o.params);
  }
  refresh_wall_geometry();  // elements, axis point, profile frame from offset and R
  dt_ = c.time_step;
  t_ = c.t_s;
  step_ = c.step;
  last_reorder_step_ = c.last_reorder_step;
  rebuilds_ = c.rebuilds;
  reorders_ = c.reorders;
  rebuild_requested_ = c.rebuild_requested;
  lost_.clear();
  max_disp_ = 0.0;  // recomputed by the next drift

  // the same summation order as the run that wrote it (same thread count), else a new cut
  ranges_.restore(c.threads == threads_ ? std::span<const std::uint32_t>(c.pass_begin)
                                        : std::span<const std::uint32_t>(),
                  config_.balance, pairs_, wall_contacts_, buffers_);
  classes_stale_ = true;  // the class follows the restored topology (World is its one writer)
  derive_classes();
  for (auto& b : buffers_.force) std::fill(b.begin(), b.end(), Vec3::Zero());
  for (auto& b : buffers_.torque) std::fill(b.begin(), b.end(), Vec3::Zero());
  for (auto& ts : thread_) {
    ts.bad = false;
    ts.first_bad_state = static_cast<std::size_t>(-1);
    ts.first_bad_load = static_cast<std::size_t>(-1);
    ts.max_disp2 = 0.0;
  }
}

}  // namespace thixodem::dem
