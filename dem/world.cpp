// World: set-up, validation, the time step choice and the step sequence. The contact pass is in
// contact_pass.cpp, list building in world_lists.cpp, diagnostics in world_diagnostics.cpp.
#include "dem/world.hpp"
#include "dem/message_format.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "dem/bonded_law.hpp"
#include "dem/integrator.hpp"

namespace thixodem::dem {
namespace {
std::string g(double x) { return format_number(x); }
std::string vec(const Vec3& v) { return format_vector(v); }
bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// The sweeps that move particles write x, v and ω of every particle of a range; the lines of
// the range's first particles were read by the neighbouring range's contact pass (their
// contact partners), so each such store first waits for the other core to give the line up.
// Asking for the lines in write mode some particles ahead (PREFETCHW) overlaps those waits
// (the sweeps' times before and after: bench/RESULTS.md, "Figures behind the code's design").
constexpr std::int64_t kPrefetchAhead = 24;  // particles: 9 cache lines of each Vec3 array
inline void prefetch_for_write(Vec3* x, Vec3* v, Vec3* w, std::int64_t k, std::int64_t end) {
  const std::int64_t a = std::min(k + kPrefetchAhead, end - 1);
  __builtin_prefetch(x + a, 1, 3);
  __builtin_prefetch(v + a, 1, 3);
  __builtin_prefetch(w + a, 1, 3);
}

// Adds the wall-clock time of a scope to one PhaseTimes entry.
class PhaseClock {
 public:
  explicit PhaseClock(double& into) : into_(into), t0_(omp_get_wtime()) {}
  ~PhaseClock() { into_ += omp_get_wtime() - t0_; }
  PhaseClock(const PhaseClock&) = delete;
  PhaseClock& operator=(const PhaseClock&) = delete;

 private:
  double& into_;
  double t0_;
};
}  // namespace

World::World(WorldConfig config, ContactParams particle_particle, ContactParams particle_wall)
    : config_(std::move(config)), pp_(particle_particle), pw_(particle_wall) {}

std::size_t World::add_particle(const Vec3& x, double radius, double density, const Vec3& v,
                                const Vec3& omega) {
  if (initialized_) throw SetupError("add_particle after initialize() is not supported");
  return p_.add(x, radius, density, v, omega);
}

std::size_t World::add_wall_set(WallSet set) {
  if (initialized_) throw SetupError("add_wall_set after initialize() is not supported");
  wall_defs_.push_back(std::move(set));
  return wall_defs_.size() - 1;
}

void World::add_extension(StepExtension* extension) { extensions_.push_back(extension); }

void World::set_bonded_law(BondedLaw* law) {
  if (law && law != bonded_law_ &&
      std::find(extensions_.begin(), extensions_.end(), static_cast<StepExtension*>(law)) != extensions_.end())
    throw SetupError("set_bonded_law: this law is registered as a plain extension already "
                     "(register a bonded law with set_bonded_law only)");
  auto old = std::find(extensions_.begin(), extensions_.end(), static_cast<StepExtension*>(bonded_law_));
  if (bonded_law_ && old != extensions_.end()) {
    if (law)
      *old = law;
    else
      extensions_.erase(old);
  } else if (law) {
    extensions_.push_back(law);
  }
  bonded_law_ = law;
}

std::optional<std::size_t> World::find_wall_set(const std::string& name) const {
  for (std::size_t k = 0; k < wall_defs_.size(); ++k)
    if (wall_defs_[k].name == name) return k;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// validation

void World::validate() const {
  check_contact_params(pp_, "particle-particle contact");
  if (!wall_defs_.empty()) check_contact_params(pw_, "particle-wall contact");
  if (!finite(config_.gravity)) throw SetupError("gravity must be finite");
  if (!(config_.dt_safety > 0.0 && config_.dt_safety <= 1.0))
    throw SetupError("dt_safety = " + g(config_.dt_safety) + " must be in (0, 1]");
  if (!(config_.dt_s >= 0.0) || !std::isfinite(config_.dt_s))
    throw SetupError("dt = " + g(config_.dt_s) + " s must be >= 0 (0 = automatic)");
  if (!(config_.skin_m >= 0.0) || !std::isfinite(config_.skin_m))
    throw SetupError("skin = " + g(config_.skin_m) + " m must be >= 0 (0 = automatic)");
  if (!(config_.overlap_tolerance >= 0.0))
    throw SetupError("overlap tolerance must be >= 0");
  if (p_.size() == 0) throw SetupError("the world has no particles");
  if (p_.size() >= std::numeric_limits<std::uint32_t>::max())
    throw SetupError("too many particles for 32-bit indices");
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const std::string who = "particle " + std::to_string(p_.id[i]);
    if (!(std::isfinite(p_.radius[i]) && p_.radius[i] > 0.0))
      throw SetupError(who + ": radius = " + g(p_.radius[i]) + " m must be > 0");
    if (!(std::isfinite(p_.density[i]) && p_.density[i] > 0.0))
      throw SetupError(who + ": density = " + g(p_.density[i]) + " kg/m3 must be > 0");
    if (!finite(p_.x[i]) || !finite(p_.v[i]) || !finite(p_.omega[i]))
      throw SetupError(who + ": position, velocity and angular velocity must be finite");
  }
  for (const auto& w : wall_defs_) {
    const std::string who = "wall '" + w.name + "'";
    if (w.params) check_contact_params(*w.params, who + " contact");
    if (w.element_count() == 0) throw SetupError(who + " has no elements");
    const WallMotion& m = w.motion;
    if (!finite(m.velocity)) throw SetupError(who + ": velocity must be finite");
    if (!(std::abs(m.axis.norm() - 1.0) < 1e-9))
      throw SetupError(who + ": the motion axis must be a unit vector");
    if (m.omega_t_s.size() != m.omega_rad_s.size())
      throw SetupError(who + ": angular speed table has unequal time and value columns");
    for (std::size_t k = 1; k < m.omega_t_s.size(); ++k)
      if (m.omega_t_s[k] < m.omega_t_s[k - 1])
        throw SetupError(who + ": angular speed table times must not decrease");
    if (m.rotates() && !w.planes.empty())
      throw SetupError(who + ": a wall set with planes cannot rotate");
    if (m.rotates() && !w.profile.empty()) {
      const bool parallel = std::abs(std::abs(m.axis.dot(w.profile_axis)) - 1.0) < 1e-9;
      const Vec3 d = w.profile_origin - m.axis_point;
      const bool on_axis = (d - d.dot(m.axis) * m.axis).norm() < 1e-9;
      if (!parallel || !on_axis)
        throw SetupError(who + ": a cylinder/cone can only rotate about its own axis");
    }
  }
  // Initial overlaps between particles, through a temporary cell grid.
  double r_max = 0.0;
  Vec3 lo = p_.x[0], hi = p_.x[0];
  for (std::size_t i = 0; i < p_.size(); ++i) {
    r_max = std::max(r_max, p_.radius[i]);
    lo = lo.cwiseMin(p_.x[i]);
    hi = hi.cwiseMax(p_.x[i]);
  }
  CellGrid grid;
  grid.configure(lo, hi, 2.0 * r_max, 4 * p_.size() + 64);
  grid.bin(p_.x);
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const std::uint32_t c = grid.cell_of[i];
    const int ix = static_cast<int>(c % static_cast<std::uint32_t>(grid.nx));
    const int iy = static_cast<int>((c / static_cast<std::uint32_t>(grid.nx)) % static_cast<std::uint32_t>(grid.ny));
    const int iz = static_cast<int>(c / static_cast<std::uint32_t>(grid.nx * grid.ny));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = ix + dx, y = iy + dy, z = iz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= grid.nx || y >= grid.ny || z >= grid.nz) continue;
          const std::size_t cc = (static_cast<std::size_t>(z) * grid.ny + y) * grid.nx + x;
          for (std::uint32_t k = grid.cell_start[cc]; k < grid.cell_start[cc + 1]; ++k) {
            const std::uint32_t j = grid.items[k];
            if (j <= i) continue;
            const double d = (p_.x[j] - p_.x[i]).norm();
            const double delta = p_.radius[i] + p_.radius[j] - d;
            const double rmin = std::min(p_.radius[i], p_.radius[j]);
            if (delta > config_.overlap_tolerance * rmin)
              throw SetupError("particles " + std::to_string(p_.id[i]) + " and " +
                               std::to_string(p_.id[j]) + " overlap by " + g(delta) + " m = " +
                               g(delta / rmin) + " of the smaller radius at the start (tolerance " +
                               g(config_.overlap_tolerance) + ")");
          }
        }
  }
}

bool World::contained(std::size_t i, std::string* which) const {
  for (std::size_t k = 0; k < wall_defs_.size(); ++k) {
    const WallSet& w = wall_defs_[k];
    const WallSetState& s = wall_state_.empty() ? WallSetState{} : wall_state_[k];
    const Vec3 offset = wall_state_.empty() ? Vec3::Zero() : s.offset;
    for (const auto& pl : w.planes) {
      if ((p_.x[i] - (pl.point + offset)).dot(pl.normal) < 0.0) {
        if (which) *which = w.name;
        return false;
      }
    }
    if (w.containment != Containment::none && !w.profile.empty()) {
      const Vec3 origin = wall_state_.empty() ? w.profile_origin : s.profile_origin;
      const Vec3 axis = wall_state_.empty() ? w.profile_axis : s.profile_axis;
      const Vec3 d = p_.x[i] - origin;
      const double z = d.dot(axis);
      const double rho = (d - z * axis).norm();
      const bool in = inside_profile(w.profile, rho, z);
      if (in != (w.containment == Containment::inside)) {
        if (which) *which = w.name;
        return false;
      }
    }
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// time step

void World::choose_time_step() {
  std::vector<LawForTimeStep> laws;
  laws.push_back({"particle-particle", pp_, false});
  bool default_wall_law = false;
  for (const auto& w : wall_defs_) {
    if (w.params)
      laws.push_back({"particle-wall '" + w.name + "'", *w.params, true});
    else
      default_wall_law = true;
  }
  if (default_wall_law) laws.push_back({"particle-wall", pw_, true});
  CriticalStep crit = critical_time_step(p_, laws);
  for (const StepExtension* e : extensions_) {
    const double d = e->critical_time_step(*this);
    if (d < crit.dt_s) {
      crit.dt_s = d;
      crit.limited_by = "an extension (bonds/clumps)";
    }
  }
  dt_.dt_crit_s = crit.dt_s;
  dt_.limited_by = crit.limited_by;
  if (config_.dt_s > 0.0) {
    dt_.dt_s = config_.dt_s;
    dt_.automatic = false;
  } else {
    dt_.dt_s = config_.dt_safety * crit.dt_s;
    dt_.automatic = true;
  }
  dt_.ratio = dt_.dt_s / dt_.dt_crit_s;
  if (!std::isfinite(dt_.dt_s) || !(dt_.dt_s > 0.0))
    throw SetupError("no finite time step: give dt explicitly");
  if (config_.refuse_unstable_dt && dt_.dt_s > dt_.dt_crit_s)
    throw SetupError("time step dt = " + g(dt_.dt_s) + " s is above the critical step " +
                     g(dt_.dt_crit_s) + " s (dt/dt_crit = " + g(dt_.ratio) +
                     "); the limit comes from the " + dt_.limited_by +
                     ". Use dt <= " + g(config_.dt_safety * dt_.dt_crit_s) +
                     " s (safety " + g(config_.dt_safety) + "), or leave dt unset.");
}

// ---------------------------------------------------------------------------------------------
// domain and walls

void World::setup_domain() {
  double r_max = 0.0, r_min = std::numeric_limits<double>::infinity();
  for (double r : p_.radius) {
    r_max = std::max(r_max, r);
    r_min = std::min(r_min, r);
  }
  skin_ = config_.skin_m > 0.0 ? config_.skin_m : 0.5 * r_min;
  Vec3 lo, hi;
  if (config_.domain_min && config_.domain_max) {
    lo = *config_.domain_min;
    hi = *config_.domain_max;
    if (!((hi - lo).minCoeff() > 0.0)) throw SetupError("domain: max must exceed min on every axis");
  } else {
    lo = p_.x[0];
    hi = p_.x[0];
    for (const Vec3& x : p_.x) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    for (const auto& w : wall_defs_) {
      for (const auto& s : w.profile) {
        for (double zz : {s.z0, s.z1}) {
          const Vec3 c = w.profile_origin + zz * w.profile_axis;
          const double rr = std::max(s.rho0, s.rho1);
          lo = lo.cwiseMin(c - Vec3::Constant(rr));
          hi = hi.cwiseMax(c + Vec3::Constant(rr));
        }
      }
      for (const auto& t : w.triangles)
        for (const Vec3* v : {&t.a, &t.b, &t.c}) {
          lo = lo.cwiseMin(*v);
          hi = hi.cwiseMax(*v);
        }
    }
    const double margin = 0.1 * (hi - lo).maxCoeff() + 4.0 * r_max + skin_;
    lo -= Vec3::Constant(margin);
    hi += Vec3::Constant(margin);
  }
  for (std::size_t i = 0; i < p_.size(); ++i)
    if ((p_.x[i].array() < lo.array()).any() || (p_.x[i].array() > hi.array()).any())
      throw SetupError("particle " + std::to_string(p_.id[i]) + " at " + vec(p_.x[i]) +
                       " m is outside the domain box " + vec(lo) + " .. " + vec(hi) + " m");
  grid_.configure(lo, hi, 2.0 * r_max + skin_, 8 * p_.size() + 1024);
}

void World::refresh_wall_geometry() {
  elements_.clear();
  for (std::size_t k = 0; k < wall_defs_.size(); ++k) {
    const WallSet& w = wall_defs_[k];
    WallSetState& s = wall_state_[k];
    const Vec3 c0 = w.motion.axis_point;
    s.axis_point = c0 + s.offset;
    s.axis = w.motion.axis;
    auto place = [&](const Vec3& x_ref) -> Vec3 { return s.axis_point + s.R * (x_ref - c0); };
    s.profile_origin = place(w.profile_origin);
    s.profile_axis = s.R * w.profile_axis;
    const auto set = static_cast<std::uint32_t>(k);
    for (const auto& pl : w.planes) {
      WallElementWorld e;
      e.kind = WallElementKind::plane;
      e.set = set;
      e.a = place(pl.point);
      e.b = s.R * pl.normal;
      elements_.push_back(e);
    }
    for (const auto& seg : w.profile) {
      WallElementWorld e;
      e.kind = WallElementKind::profile_segment;
      e.set = set;
      e.segment = seg;
      elements_.push_back(e);
    }
    for (const auto& t : w.triangles) {
      WallElementWorld e;
      e.kind = WallElementKind::triangle;
      e.set = set;
      e.a = place(t.a);
      e.b = place(t.b);
      e.c = place(t.c);
      elements_.push_back(e);
    }
  }
}

void World::update_walls(double t_begin, double dt) {
  const double t_mid = t_begin + 0.5 * dt;
  for (std::size_t k = 0; k < wall_defs_.size(); ++k) {
    const WallMotion& m = wall_defs_[k].motion;
    WallSetState& s = wall_state_[k];
    s.omega = s.omega_override ? s.omega_override_value : m.omega_at(t_mid);
    s.velocity = s.velocity_override ? s.velocity_override_value : m.velocity_at(t_mid);
    s.omega_vec = s.omega * m.axis;
    if (dt > 0.0) {
      s.angle += s.omega * dt;
      s.offset += s.velocity * dt;
      s.R = Eigen::AngleAxisd(s.angle, m.axis).toRotationMatrix();
    }
  }
  refresh_wall_geometry();
}

void World::set_contact_params(const ContactParams& particle_particle,
                               const ContactParams& particle_wall) {
  check_contact_params(particle_particle, "particle-particle contact");
  check_contact_params(particle_wall, "particle-wall contact");
  const ContactParams old_pp = pp_, old_pw = pw_;
  pp_ = particle_particle;
  pw_ = particle_wall;
  try {
    recheck_time_step();  // an automatic step follows the new critical one; a fixed one is checked
  } catch (...) {
    pp_ = old_pp;
    pw_ = old_pw;
    throw;
  }
  pp_coeffs_ = viscous_coefficients(pp_);
  for (std::size_t k = 0; k < wall_defs_.size(); ++k)
    if (!wall_defs_[k].params) {
      wall_state_[k].params = pw_;
      wall_state_[k].coeffs = viscous_coefficients(pw_);
    }
}

void World::set_time_step(double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) throw SetupError("dt = " + g(dt_s) + " s must be > 0");
  const WorldConfig saved = config_;
  const TimeStepInfo old = dt_;
  config_.dt_s = dt_s;
  try {
    choose_time_step();
  } catch (...) {
    config_ = saved;
    dt_ = old;
    throw;
  }
  config_ = saved;
}

void World::set_dt_safety(double fraction) {
  if (!(fraction > 0.0 && fraction <= 1.0))
    throw SetupError("dt_safety = " + g(fraction) + " must be in (0, 1]");
  const double old = config_.dt_safety;
  config_.dt_safety = fraction;
  try {
    recheck_time_step();
  } catch (...) {
    config_.dt_safety = old;
    throw;
  }
}

void World::recheck_time_step() {
  if (!dt_.automatic) {
    set_time_step(dt_.dt_s);
    return;
  }
  const TimeStepInfo old = dt_;
  try {
    choose_time_step();
  } catch (...) {
    dt_ = old;
    throw;
  }
}

void World::set_wall_angular_speed(std::size_t set, double omega_rad_s) {
  WallSetState& s = wall_state_.at(set);
  const WallSet& w = wall_defs_.at(set);
  if (omega_rad_s != 0.0 && !w.planes.empty())
    throw SetupError("wall '" + w.name + "': a wall set with planes cannot rotate");
  s.omega_override = true;
  s.omega_override_value = omega_rad_s;
}

void World::set_wall_velocity(std::size_t set, const Vec3& velocity_m_s) {
  WallSetState& s = wall_state_.at(set);
  s.velocity_override = true;
  s.velocity_override_value = velocity_m_s;
}

// ---------------------------------------------------------------------------------------------
// initialisation and the step

void World::initialize() {
  if (initialized_) return;
  validate();
  threads_ = config_.threads > 0 ? config_.threads : omp_get_max_threads();
  threads_ = std::clamp(threads_, 1, 64);
  pp_coeffs_ = viscous_coefficients(pp_);
  wall_state_.assign(wall_defs_.size(), WallSetState{});
  for (std::size_t k = 0; k < wall_defs_.size(); ++k) {
    const WallSet& w = wall_defs_[k];
    WallSetState& s = wall_state_[k];
    s.params = w.params ? *w.params : pw_;
    s.coeffs = viscous_coefficients(s.params);
    double extent = 0.0;
    auto dist_axis = [&](const Vec3& x) {
      const Vec3 d = x - w.motion.axis_point;
      return (d - d.dot(w.motion.axis) * w.motion.axis).norm();
    };
    for (const auto& t : w.triangles)
      extent = std::max({extent, dist_axis(t.a), dist_axis(t.b), dist_axis(t.c)});
    s.rotation_extent = extent;  // planes never rotate; profiles rotate about themselves
  }
  update_walls(0.0, 0.0);
  // particles must start inside the walls that contain them, and not deep in any wall
  for (std::size_t i = 0; i < p_.size(); ++i) {
    std::string which;
    if (!contained(i, &which))
      throw SetupError("particle " + std::to_string(p_.id[i]) + " at " + vec(p_.x[i]) +
                       " m is outside wall '" + which + "'");
    for (const auto& e : elements_) {
      Vec3 point, normal;
      double dist;
      wall_closest_point(e, wall_state_[e.set], p_.x[i], point, normal, dist);
      const double delta = p_.radius[i] - dist;
      if (delta > config_.overlap_tolerance * p_.radius[i])
        throw SetupError("particle " + std::to_string(p_.id[i]) + " at " + vec(p_.x[i]) +
                         " m overlaps wall '" + wall_defs_[e.set].name + "' by " + g(delta) +
                         " m = " + g(delta / p_.radius[i]) + " of its radius at the start (tolerance " +
                         g(config_.overlap_tolerance) + ")");
    }
  }
  choose_time_step();
  setup_domain();
  index_of_id_.assign(p_.size(), 0);
  for (std::size_t i = 0; i < p_.size(); ++i) index_of_id_[p_.id[i]] = static_cast<std::uint32_t>(i);
  bonded_entries_.clear();  // allocated with the first bonded entry (derive_classes, set_pair_state)
  bonded_total_ = 0;
  buffers_.force.assign(static_cast<std::size_t>(threads_), std::vector<Vec3>(p_.size(), Vec3::Zero()));
  buffers_.torque.assign(static_cast<std::size_t>(threads_), std::vector<Vec3>(p_.size(), Vec3::Zero()));
  thread_.assign(static_cast<std::size_t>(threads_), ThreadScratch{});
  ranges_.reset(threads_);
  for (auto& ts : thread_) {
    ts.wall_force.assign(wall_defs_.size(), Vec3::Zero());
    ts.wall_torque.assign(wall_defs_.size(), Vec3::Zero());
    ts.wall_power.assign(wall_defs_.size(), 0.0);
    ts.wall_count.assign(wall_defs_.size(), 0);
  }
  initialized_ = true;
  rebuild_lists(true);
  contact_pass(0.0);  // forces at t = 0; a fresh contact's spring starts at zero
  for (StepExtension* e : extensions_) e->add_forces(*this, buffers_);
  reduce_sweep<ReduceSweep::loads_only>();
  check_finite();
}

void World::first_half_and_drift() {
  const double dt = dt_.dt_s;
  const double h = 0.5 * dt;
  Vec3* const x = p_.x.data();
  Vec3* const v = p_.v.data();
  Vec3* const w = p_.omega.data();
  const Vec3* const f = p_.force.data();
  const Vec3* const t = p_.torque.data();
  const double* const im = p_.inv_mass.data();
  const double* const ii = p_.inv_inertia.data();
  const std::int32_t* const clump = p_.clump.data();
  const Vec3* const xb = x_at_build_.data();
#pragma omp parallel num_threads(threads_)
  {
    double md2 = 0.0;
    // the contact pass's particle ranges: each particle's state and loads stay in the cache
    // of the core that computes its contacts (a line fetched from the other core is slow,
    // docs/DEM.md §5)
    for (int r = omp_get_thread_num(); r < threads_; r += omp_get_num_threads()) {
      const std::int64_t k_end = ranges_.end(r);
      for (std::int64_t k = ranges_.begin(r); k < k_end; ++k) {
        prefetch_for_write(x, v, w, k, k_end);
        if (clump[k] < 0) {
          kick(v[k], w[k], f[k], t[k], im[k], ii[k], h);
          drift(x[k], v[k], dt);
        }
        md2 = std::max(md2, (x[k] - xb[k]).squaredNorm());
      }
    }
    thread_[static_cast<std::size_t>(omp_get_thread_num())].max_disp2 = md2;
  }
  double md2 = 0.0;
  for (const auto& ts : thread_) md2 = std::max(md2, ts.max_disp2);
  max_disp_ = std::sqrt(md2);
}

// The end of a step in one sweep over each thread's particles: Particles::force/torque = the
// range's buffer (plus every other buffer when extensions wrote into them, in buffer order:
// deterministic for a given thread count) + m g, the buffers zeroed for the next pass, the
// NaN/Inf check, and — by `sweep` — the second half-kick of free particles, and in advance()
// also the first half-kick and drift of the next step (the two half-kicks stay two additions,
// so advance(n) is bit-identical to n × step()).
template <World::ReduceSweep sweep>
void World::reduce_sweep() {
  const double dt = dt_.dt_s;
  const double h = 0.5 * dt;
  // The contact pass leaves each particle's loads in its own range's buffer (the ghost pull);
  // an extension's add_forces may write any buffer: then every buffer is summed.
  bool others = false;
  for (const StepExtension* e : extensions_) others = others || e->wrote_force_buffers();
  const int nb = others ? threads_ : 0;
  const Vec3 gvec = config_.gravity;
  Vec3* bf[64];
  Vec3* bt[64];
  for (int b = 0; b < threads_ && b < 64; ++b) {
    bf[b] = buffers_.force[static_cast<std::size_t>(b)].data();
    bt[b] = buffers_.torque[static_cast<std::size_t>(b)].data();
  }
  Vec3* const x = p_.x.data();
  Vec3* const v = p_.v.data();
  Vec3* const w = p_.omega.data();
  Vec3* const F = p_.force.data();
  Vec3* const T = p_.torque.data();
  const double* const m = p_.mass.data();
  const double* const im = p_.inv_mass.data();
  const double* const ii = p_.inv_inertia.data();
  const std::int32_t* const clump = p_.clump.data();
  const Vec3* const xb = x_at_build_.data();
#pragma omp parallel num_threads(threads_)
  {
    bool bad = false;
    std::size_t first_state = static_cast<std::size_t>(-1), first_load = static_cast<std::size_t>(-1);
    double md2 = 0.0;
    // the contact pass's particle ranges: each particle's state and loads stay in the cache
    // of the core that computes its contacts (a line fetched from the other core is slow,
    // docs/DEM.md §5)
    for (int r = omp_get_thread_num(); r < threads_; r += omp_get_num_threads()) {
      const std::int64_t k_end = ranges_.end(r);
      for (std::int64_t k = ranges_.begin(r); k < k_end; ++k) {
        prefetch_for_write(x, v, w, k, k_end);
        Vec3 f = m[k] * gvec + bf[r][k];
        Vec3 t = bt[r][k];
        bf[r][k].setZero();
        bt[r][k].setZero();
        for (int b = 0; b < nb; ++b) {  // only when extensions wrote other buffers too
          if (b == r) continue;
          f += bf[b][k];
          t += bt[b][k];
          bf[b][k].setZero();
          bt[b][k].setZero();
        }
        F[k] = f;
        T[k] = t;
        // one sum each catches any NaN/Inf (NaN and ±Inf propagate through +): the state the
        // contact pass saw, and the loads it produced (a NaN born in one particle reaches its
        // contact partners' loads in the same step; check_finite names where it was born)
        const double s_state = x[k].sum() + v[k].sum() + w[k].sum();
        const double s_load = f.sum() + t.sum();
        if (!std::isfinite(s_state + s_load)) {  // stop before it moves on: reported at this step
          bad = true;
          const auto kk = static_cast<std::size_t>(k);
          if (!std::isfinite(s_state)) first_state = std::min(first_state, kk);
          else first_load = std::min(first_load, kk);
          continue;
        }
        if constexpr (sweep == ReduceSweep::kick || sweep == ReduceSweep::kick_and_drift) {
          if (clump[k] < 0) kick(v[k], w[k], f, t, im[k], ii[k], h);  // end of step n
        }
        if constexpr (sweep == ReduceSweep::kick_and_drift) {
          if (clump[k] < 0) {
            kick(v[k], w[k], f, t, im[k], ii[k], h);  // start of step n+1
            drift(x[k], v[k], dt);
          }
          md2 = std::max(md2, (x[k] - xb[k]).squaredNorm());
        }
      }
    }
    ThreadScratch& ts = thread_[static_cast<std::size_t>(omp_get_thread_num())];
    if constexpr (sweep == ReduceSweep::kick_and_drift) ts.max_disp2 = md2;
    if (bad) {
      ts.bad = true;
      ts.first_bad_state = std::min(ts.first_bad_state, first_state);
      ts.first_bad_load = std::min(ts.first_bad_load, first_load);
    }
  }
  if constexpr (sweep == ReduceSweep::kick_and_drift) {
    double md2 = 0.0;
    for (const auto& ts : thread_) md2 = std::max(md2, ts.max_disp2);
    max_disp_ = std::sqrt(md2);
  }
}

void World::check_finite() const {
  bool bad = false;
  std::size_t first_state = p_.size(), first_load = p_.size();
  for (const auto& ts : thread_) {
    bad |= ts.bad;
    first_state = std::min(first_state, ts.first_bad_state);
    first_load = std::min(first_load, ts.first_bad_load);
  }
  if (!bad) return;
  // Name the particle where the NaN was born: one whose own state (x, v, ω) was already
  // non-finite when the contact pass ran; its contact partners only received non-finite loads.
  const std::size_t i = first_state < p_.size() ? first_state : first_load;
  if (i < p_.size())
    throw SimulationError("non-finite state (NaN/Inf) in particle " + std::to_string(p_.id[i]) +
                              " at step " + std::to_string(step_) + " (t = " + g(t_) + " s)" +
                              (first_state < p_.size() ? "" : ": its loads (an exploding contact)"),
                          step_, p_.id[i], describe_particle(i));
  // the sums overflowed although every value is finite: treat as a blow-up too
  throw SimulationError("state overflow at step " + std::to_string(step_), step_, 0, "");
}

void World::step() {
  if (!initialized_) initialize();
  PhaseClock all(times_.stepping_s);
  {
    PhaseClock c(times_.integrate_s);
    first_half_and_drift();
  }
  middle_of_step();
  {
    PhaseClock c(times_.integrate_s);
    reduce_sweep<ReduceSweep::kick>();
  }
  if (!extensions_.empty()) {
    PhaseClock c(times_.extensions_s);
    for (StepExtension* e : extensions_) e->after_kick(*this);
  }
  check_finite();
  if (!extensions_.empty()) {
    PhaseClock c(times_.extensions_s);
    for (StepExtension* e : extensions_) e->end_of_step(*this);
  }
}

// From the drifted positions to the complete forces of the new step (§2 of docs/DEM.md, items
// 2–6): time, walls, after_drift hooks, list rebuild if stale, contact pass, add_forces hooks.
void World::middle_of_step() {
  const double dt = dt_.dt_s;
  const double t_begin = t_;
  t_ = t_begin + dt;
  ++step_;
  update_walls(t_begin, dt);
  if (!extensions_.empty()) {  // members were moved by the extension: recompute the displacement
    PhaseClock c(times_.extensions_s);
    for (StepExtension* e : extensions_) e->after_drift(*this);
    double md2 = 0.0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      md2 = std::max(md2, (p_.x[i] - x_at_build_[i]).squaredNorm());
    max_disp_ = std::sqrt(md2);
  }
  double wall_disp = 0.0;
  for (const auto& s : wall_state_) wall_disp = std::max(wall_disp, s.displacement_since_build());
  // the measured balance: new shares every balance_interval_steps, applied by the rebuild if
  // one is due anyway, else by a new partition of the current lists
  const bool reshare = threads_ > 1 && config_.balance == RangeBalance::measured &&
                       ranges_.interval_done(config_.balance_interval_steps) &&
                       ranges_.rebalance(config_.balance_min_move);
  if (rebuild_requested_ || 2.0 * max_disp_ >= skin_ || max_disp_ + wall_disp >= skin_) {
    PhaseClock c(times_.neighbor_s);
    rebuild_lists(true);
  } else if (reshare) {
    PhaseClock c(times_.neighbor_s);
    ranges_.partition(pairs_, wall_contacts_, buffers_);
  }
  {
    PhaseClock c(times_.contact_s);
    contact_pass(dt);
  }
  if (!extensions_.empty()) {
    PhaseClock c(times_.extensions_s);
    for (StepExtension* e : extensions_) e->add_forces(*this, buffers_);
  }
  for (auto& s : wall_state_) s.work += s.power * dt;
}

// Without extensions nothing may observe the state between the end of one step and the start
// of the next, so the reduction + second half-kick of step n and the first half-kick + drift of
// step n+1 run in one sweep over the particles (one pass over memory and one OpenMP region
// fewer per step). The two half-kicks stay two separate additions: bit-identical to step().
void World::advance(std::uint64_t steps) {
  if (!initialized_) initialize();
  if (steps == 0) return;
  if (!extensions_.empty()) {
    for (std::uint64_t k = 0; k < steps; ++k) step();
    return;
  }
  PhaseClock all(times_.stepping_s);
  {
    PhaseClock c(times_.integrate_s);
    first_half_and_drift();
  }
  middle_of_step();
  for (std::uint64_t k = 1; k < steps; ++k) {
    {
      PhaseClock c(times_.integrate_s);
      reduce_sweep<ReduceSweep::kick_and_drift>();
    }
    check_finite();  // a NaN born in the forces of step_ is reported at step_
    middle_of_step();
  }
  PhaseClock c(times_.integrate_s);
  reduce_sweep<ReduceSweep::kick>();
  check_finite();
}


// ---------------------------------------------------------------------------------------------
// coupling API

void World::set_clump(std::size_t index, std::int32_t clump) {
  p_.clump.at(index) = clump;
  derive_class(index);
  rebuild_requested_ = true;
}

void World::derive_class(std::size_t i) {
  const ParticleClass c = p_.clump[i] >= 0                                  ? ParticleClass::clumped
                          : i < bonded_entries_.size() && bonded_entries_[i] > 0 ? ParticleClass::flocculated
                                                                                 : ParticleClass::dispersed;
  p_.class_id[i] = static_cast<std::uint8_t>(c);
}

void World::derive_classes() {
  const std::size_t n = p_.size();
  // Without a bonded entry now or before, every count is and stays zero and the classes are
  // what set_clump made them (a renumbering moves them with their particles): nothing to do —
  // the common case of a rebuild. The counts stay unallocated until a bonded entry appears.
  if (pairs_.special == 0 && bonded_total_ == 0 && !classes_stale_) return;
  classes_stale_ = false;
  if (pairs_.special > 0 || bonded_total_ > 0) {
    bonded_entries_.assign(n, 0U);
    bonded_total_ = 0;
    for (std::size_t i = 0; i + 1 < pairs_.offset.size() && i < n; ++i)
      for (std::uint32_t e = pairs_.offset[i]; e < pairs_.offset[i + 1]; ++e)
        if (pairs_.state[e] == PairState::bonded) {
          ++bonded_entries_[i];
          ++bonded_entries_[pairs_.j[e]];
          bonded_total_ += 2;
        }
  }
  for (std::size_t i = 0; i < n; ++i) derive_class(i);
}

namespace {
// The entry of pair (i, j) in either owner's row, or −1.
std::int64_t find_pair(const PairList& l, std::size_t i, std::size_t j) {
  if (i == j || i + 1 >= l.offset.size() || j + 1 >= l.offset.size()) return -1;
  for (std::uint32_t e = l.offset[i]; e < l.offset[i + 1]; ++e)
    if (l.j[e] == j) return e;
  for (std::uint32_t e = l.offset[j]; e < l.offset[j + 1]; ++e)
    if (l.j[e] == i) return e;
  return -1;
}
}  // namespace

PairState World::pair_state(std::size_t i, std::size_t j) const {
  const std::int64_t e = find_pair(pairs_, i, j);
  return e < 0 ? PairState::dispersed : pairs_.state[static_cast<std::size_t>(e)];
}

std::int32_t World::pair_law_slot(std::size_t i, std::size_t j) const {
  const std::int64_t e = find_pair(pairs_, i, j);
  return e < 0 ? -1 : pairs_.law_slot[static_cast<std::size_t>(e)];
}

bool World::set_pair_state(std::size_t i, std::size_t j, PairState state, std::int32_t law_slot) {
  const std::int64_t e = find_pair(pairs_, i, j);
  if (e < 0) return false;
  const auto k = static_cast<std::size_t>(e);
  const bool was = pairs_.state[k] != PairState::dispersed || pairs_.law_slot[k] >= 0;
  const bool was_bonded = pairs_.state[k] == PairState::bonded;
  const bool now_bonded = state == PairState::bonded;
  if (was_bonded != now_bonded) {
    if (bonded_entries_.size() != p_.size()) bonded_entries_.assign(p_.size(), 0U);
    for (const std::size_t q : {i, j}) {
      if (now_bonded) {
        ++bonded_entries_[q];
        ++bonded_total_;
      } else {
        --bonded_entries_[q];
        --bonded_total_;
      }
      derive_class(q);
    }
  }
  pairs_.state[k] = state;
  pairs_.law_slot[k] = law_slot;
  const bool now = state != PairState::dispersed || law_slot >= 0;
  if (now && !was) ++pairs_.special;
  if (was && !now) --pairs_.special;
  return true;
}

}  // namespace thixodem::dem
