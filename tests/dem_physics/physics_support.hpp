#pragma once
// Shared pieces of the DEM physics tests: analytic solutions written out here (independently of
// the engine's own helper functions, which the tests compare against them), energy and momentum
// sums, and two small test rigs (StepExtensions) that constrain particles.
//
// Conventions: SI units; particle ids are the insertion order (World::add_particle) and the
// engine renumbers particles at initialize(), so a test always goes through World::index_of(id).
#include <cmath>
#include <cstdint>
#include <algorithm>
#include <cstring>
#include <utility>
#include <limits>
#include <numbers>
#include <vector>

#include "dem/packing.hpp"
#include "dem/world.hpp"

namespace dem_physics {

using thixodem::dem::ContactParams;
using thixodem::dem::Particles;
using thixodem::dem::StepExtension;
using thixodem::dem::Vec3;
using thixodem::dem::World;
using thixodem::dem::WorldConfig;

constexpr double pi = std::numbers::pi;

// m = ρ (4/3) π r³ and I = (2/5) m r² of a solid sphere, written here rather than taken from
// dem/particles.hpp so that a wrong engine formula cannot cancel out of a test.
inline double mass_of(double r, double rho) { return rho * 4.0 / 3.0 * pi * r * r * r; }
inline double inertia_of(double r, double rho) { return 0.4 * mass_of(r, rho) * r * r; }

// ---- linear spring–dashpot, one normal contact ----------------------------------------------
// m* δ'' + c δ' + k δ = 0 with c = 2ζ√(m* k), δ(0) = 0, δ'(0) = v0 (approach speed):
//   δ(t) = (v0/ω_d) e^{−ζω0 t} sin(ω_d t),  ω0 = √(k/m*),  ω_d = ω0 √(1−ζ²).
// Textbook (the contact ends when δ returns to 0, the dashpot may pull in tension at the end):
//   e = exp(−πζ/√(1−ζ²)),  t_c = π/ω_d.
// No-tension law (the contact force k δ + c δ' is clamped at 0, dem/contact_law_viscous.hpp):
// the force first vanishes at phase θ_f = ω_d t_f solving k δ + c δ' = 0, i.e.
//   sin θ (1 − 2ζ²)/√(1−ζ²) + 2ζ cos θ = 0   →   θ_f = π − atan2(2ζ√(1−ζ²), 1 − 2ζ²);
// from then on no force acts: the bodies separate at the speed they have at t_f,
//   e = −δ'(t_f)/v0 = e^{−ζθ_f/√(1−ζ²)} (−cos θ_f + ζ/√(1−ζ²) sin θ_f),
// and the overlap left at t_f, δ_f = δ(t_f), closes in δ_f/(e v0) more.
// For ζ = 0 both forms give e = 1 and t_c = π/ω0.
struct SpringDashpotImpact {
  double omega0 = 0.0, omega_d = 0.0, zeta = 0.0, v0 = 0.0;
  double e_textbook = 0.0, t_textbook = 0.0;  // overlap-based, with tension
  double e = 0.0;                             // no-tension law
  double t_force = 0.0;                       // duration of a non-zero force
  double t_overlap = 0.0;                     // duration of a positive overlap
  double delta(double t) const {              // overlap while the force is on (t ≤ t_force)
    return v0 / omega_d * std::exp(-zeta * omega0 * t) * std::sin(omega_d * t);
  }
};

inline SpringDashpotImpact spring_dashpot_impact(double k, double m_eff, double zeta, double v0) {
  SpringDashpotImpact a;
  a.omega0 = std::sqrt(k / m_eff);
  a.zeta = zeta;
  a.v0 = v0;
  const double s = std::sqrt(1.0 - zeta * zeta);
  a.omega_d = a.omega0 * s;
  a.e_textbook = std::exp(-pi * zeta / s);
  a.t_textbook = pi / a.omega_d;
  const double theta = pi - std::atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta);
  a.t_force = theta / a.omega_d;
  a.e = std::exp(-zeta * theta / s) * (-std::cos(theta) + zeta / s * std::sin(theta));
  const double delta_f = a.delta(a.t_force);
  a.t_overlap = a.t_force + delta_f / (a.e * v0);
  return a;
}

// ---- stability limit of the engine's scheme ---------------------------------------------------
// Velocity Verlet with the dashpot fed the half-step velocity u = v(n+½) (dem/integrator.hpp),
// for ẍ = −ω² x − 2ζω ẋ: x' = x + Δt u, u' = u + Δt(−ω² x' − 2ζω u). In X = ωx and Ω = ωΔt the
// amplification matrix is [[1, Ω], [−Ω, 1 − Ω² − 2ζΩ]]; we return its spectral radius, so the
// tests can check a claimed critical step against the eigenvalues themselves.
inline double verlet_spectral_radius(double Omega, double zeta) {
  const double a = 1.0, b = Omega, c = -Omega, d = 1.0 - Omega * Omega - 2.0 * zeta * Omega;
  const double tr = a + d, det = a * d - b * c;
  const double disc = tr * tr / 4.0 - det;
  if (disc >= 0.0) {
    const double r = std::sqrt(disc);
    return std::max(std::abs(tr / 2.0 + r), std::abs(tr / 2.0 - r));
  }
  return std::sqrt(det);  // complex pair: |λ|² = det
}

// ---- sums over the particles ------------------------------------------------------------------
struct Momenta {
  Vec3 P = Vec3::Zero();  // Σ m v
  Vec3 L = Vec3::Zero();  // Σ (m x × v + I ω), about the origin
  double P_scale = 0.0;   // Σ m |v|: what rounding errors of P are relative to
  double L_scale = 0.0;   // Σ (m |x| |v| + I |ω|)
};
inline Momenta momenta(const World& w) {
  const Particles& p = w.particles();
  Momenta m;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double mi = mass_of(p.radius[i], p.density[i]);
    const double Ii = inertia_of(p.radius[i], p.density[i]);
    m.P += mi * p.v[i];
    m.L += mi * p.x[i].cross(p.v[i]) + Ii * p.omega[i];
    m.P_scale += mi * p.v[i].norm();
    m.L_scale += mi * p.x[i].norm() * p.v[i].norm() + Ii * p.omega[i].norm();
  }
  return m;
}

inline double kinetic_energy(const World& w) {
  const auto e = w.energies();
  return e.kinetic_translational + e.kinetic_rotational;
}

// Largest particle speed (centre), m/s.
inline double max_speed(const World& w) {
  double v = 0.0;
  for (const Vec3& vi : w.particles().v) v = std::max(v, vi.norm());
  return v;
}

// ---- energy audit -------------------------------------------------------------------------
// "The total energy never grows without work done on the system", step by step, with a
// tolerance that is an upper bound of what the scheme itself may add in one step, contact by
// contact (derived below), so that any larger rise is energy created by the model:
//  * a contact that starts between two steps enters the discrete energy with the elastic
//    energy of its first overlap and first tangential spring, ½ k_n δ1² + ½ k_s ξ1², that no
//    kick has paid for yet; δ1, |ξ1| ≤ u Δt with u the relative speed of the contact points
//    (bounded by |v_j − v_i| + |ω_i| r_i + |ω_j| r_j, walls: |v − v_wall| + |ω| r), so
//    ≤ ½ (k_n + k_s) (u Δt)²;
//  * an ongoing contact: velocity Verlet keeps H̃ = E − (ωΔt)²/8 · k δ² (harmonic contact) so E
//    itself may rise by (ωΔt)²/4 · k δ u Δt per step (ω² = k_n/m*), and likewise for the
//    tangential spring (ω_t² = 3.5 k_s/m*, k_s|ξ| ≤ f (k_n δ + c_n u)); both counted twice;
//  * rounding: 1e-13 of the energy terms' magnitudes.
// Work done by moving walls in the step (World::wall_work) is added to the allowance.
class EnergyAudit {
 public:
  double max_ratio = 0.0;        // max over steps of rise / tolerance (≤ 1: nothing created)
  double max_rise = 0.0;         // J
  std::uint64_t worst_step = 0;  // where max_ratio occurred
  double worst_tolerance = 0.0;

  explicit EnergyAudit(const World& w) { snapshot(w); }

  // Call after every World::step().
  void check(const World& w) {
    const auto e = w.energies();
    const double E = e.total(), W = w.wall_work();
    const double dt = w.dt_s();
    const Particles& p = w.particles();
    double tol = 1e-13 * (std::abs(e.kinetic_translational) + std::abs(e.kinetic_rotational) +
                          std::abs(e.gravitational) + std::abs(e.elastic));
    auto speed = [&](std::uint32_t id, std::uint32_t i) {  // max of before and after the step
      return std::max(v_[id].norm(), p.v[i].norm());
    };
    auto spin = [&](std::uint32_t id, std::uint32_t i) {
      return std::max(w_[id].norm(), p.omega[i].norm()) * p.radius[i];
    };
    auto allowance = [&](const ContactParams& law, double m_eff, double delta, double u, bool fresh) {
      if (fresh) return 0.5 * (law.k_n + law.k_s) * u * u * dt * dt;
      const double c_n = 2.0 * law.C_n * std::sqrt(m_eff * law.k_n);
      const double normal = 0.25 * law.k_n / m_eff * dt * dt * law.k_n * delta * u * dt;
      const double tangential = 0.25 * 3.5 * law.k_s / m_eff * dt * dt * law.friction *
                                (law.k_n * delta + c_n * u) * u * dt;
      return 2.0 * (normal + tangential);
    };
    std::vector<std::pair<std::int64_t, std::int64_t>> keys;
    const ContactParams& pp = w.particle_params();
    for (const auto& c : w.contacts()) {
      if (!(c.overlap > 0.0)) continue;
      const std::int64_t a = std::min(c.id_i, c.id_j), b = std::max(c.id_i, c.id_j);
      keys.emplace_back(a, b);
      const bool fresh = !std::binary_search(keys_.begin(), keys_.end(), keys.back());
      const double mi = p.mass[c.i], mj = p.mass[c.j];
      const Vec3 dv = p.v[c.j] - p.v[c.i], dv0 = v_[c.id_j] - v_[c.id_i];
      const double u = std::max(dv.norm(), dv0.norm()) + spin(c.id_i, c.i) + spin(c.id_j, c.j);
      tol += allowance(pp, mi * mj / (mi + mj), c.overlap, u, fresh);
    }
    for (const auto& c : w.wall_contacts()) {
      if (!(c.overlap > 0.0)) continue;
      keys.emplace_back(-1 - static_cast<std::int64_t>(c.element), c.id);
      const bool fresh = !std::binary_search(keys_.begin(), keys_.end(), keys.back());
      const auto& s = w.wall_state(c.wall_set);
      const double u = speed(c.id, c.particle) + s.surface_velocity(c.point).norm() +
                       spin(c.id, c.particle);
      tol += allowance(s.params, p.mass[c.particle], c.overlap, u, fresh);
    }
    const double rise = (E - E_) - (W - W_);
    if (rise > max_rise) max_rise = rise;
    if (rise / tol > max_ratio) {
      max_ratio = rise / tol;
      worst_step = w.step_count();
      worst_tolerance = tol;
    }
    std::sort(keys.begin(), keys.end());
    keys_.swap(keys);
    E_ = E;
    W_ = W;
    store_velocities(w);
  }

 private:
  void snapshot(const World& w) {
    E_ = w.energies().total();
    W_ = w.wall_work();
    keys_.clear();
    for (const auto& c : w.contacts())
      if (c.overlap > 0.0) keys_.emplace_back(std::min(c.id_i, c.id_j), std::max(c.id_i, c.id_j));
    for (const auto& c : w.wall_contacts())
      if (c.overlap > 0.0) keys_.emplace_back(-1 - static_cast<std::int64_t>(c.element), c.id);
    std::sort(keys_.begin(), keys_.end());
    store_velocities(w);
  }
  void store_velocities(const World& w) {  // by persistent id
    const Particles& p = w.particles();
    v_.resize(p.size());
    w_.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      v_[p.id[i]] = p.v[i];
      w_[p.id[i]] = p.omega[i];
    }
  }
  double E_ = 0.0, W_ = 0.0;
  std::vector<std::pair<std::int64_t, std::int64_t>> keys_;
  std::vector<Vec3> v_, w_;
};

// Largest distance |x_a − x_b| of matching particles (by id) of two worlds.
inline double max_position_difference(const World& a, const World& b) {
  double d = 0.0;
  for (std::uint32_t id = 0; id < a.particles().size(); ++id)
    d = std::max(d, (a.particles().x[a.index_of(id)] - b.particles().x[b.index_of(id)]).norm());
  return d;
}

// Whether the full particle states of two worlds are bit-identical (same ids at same indices).
inline bool bit_identical(const World& a, const World& b) {
  const Particles &p = a.particles(), &q = b.particles();
  auto same = [](const auto& u, const auto& v) {
    return u.size() == v.size() &&
           std::memcmp(u.data(), v.data(), u.size() * sizeof(u[0])) == 0;
  };
  return same(p.x, q.x) && same(p.v, q.v) && same(p.omega, q.omega) && same(p.force, q.force) &&
         same(p.torque, q.torque) && same(p.id, q.id);
}

// ---- scenes ----------------------------------------------------------------------------------
// An open box: floor z = z0 and four side planes at x0, x1, y0, y1, all in one wall set "box".
inline thixodem::dem::WallSet open_box(const Vec3& lo, const Vec3& hi) {
  thixodem::dem::WallSet box;
  box.name = "box";
  box.planes.push_back({lo, Vec3::UnitZ()});
  box.planes.push_back({lo, Vec3::UnitX()});
  box.planes.push_back({lo, Vec3::UnitY()});
  box.planes.push_back({hi, -Vec3::UnitX()});
  box.planes.push_back({hi, -Vec3::UnitY()});
  return box;
}

// Seeded random loose packing (no overlaps) of `count` spheres, radii uniform in [r_min, r_max],
// inside the box [lo, hi] (ids in placement order).
inline void add_packing(World& w, std::size_t count, double r_min, double r_max, const Vec3& lo,
                        const Vec3& hi, double rho, std::uint64_t seed) {
  thixodem::dem::PackingSpec s;
  s.count = count;
  s.r_min = r_min;
  s.r_max = r_max;
  s.seed = seed;
  s.region.shape = thixodem::dem::PackingRegion::Shape::box;
  s.region.box_min = lo;
  s.region.box_max = hi;
  for (const auto& q : thixodem::dem::random_loose_packing(s)) w.add_particle(q.x, q.radius, rho);
}

// ---- test rigs ----------------------------------------------------------------------------------
// Locks the spin of chosen particles (ω = 0 before every force evaluation and after every
// kick): a sphere that cannot roll is the "sliding block" of the friction test.
class SpinLock final : public StepExtension {
 public:
  std::vector<std::uint32_t> ids;
  void after_drift(World& w) override { zero(w); }
  void after_kick(World& w) override { zero(w); }

 private:
  void zero(World& w) {
    for (std::uint32_t id : ids) w.particles().omega[w.index_of(id)].setZero();
  }
};

// Holds chosen particles still at their starting positions (x fixed, v = ω = 0 whenever the
// contact pass looks at them): a kinematic support, as a rheometer's sample holder would be.
class Holder final : public StepExtension {
 public:
  struct Held {
    std::uint32_t id;
    Vec3 x;
  };
  std::vector<Held> held;
  void hold(const World& w, std::uint32_t id) {
    held.push_back({id, w.particles().x[w.index_of(id)]});
  }
  void after_drift(World& w) override {
    Particles& p = w.particles();
    for (const Held& h : held) {
      const std::uint32_t i = w.index_of(h.id);
      p.x[i] = h.x;
      p.v[i].setZero();
      p.omega[i].setZero();
    }
  }
};

}  // namespace dem_physics
