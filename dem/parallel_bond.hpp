#pragma once
// Parallel bond between two flocculated particles (paper §2.1, Fig. 1(b); Potyondy & Cundall
// 2004, "A bonded-particle model for rock", Int. J. Rock Mech. Min. Sci. 41:1329-1364, §2.2).
//
// Engine-independent: plain data + pure functions on Eigen vectors. The engine calls
// `step_bond` once per bonded pair per time step (allocation-free, inline), then
// `bond_break_mode` (division-free) to test the break criteria, queues breaks and applies
// `mark_broken` after its force loop; `bond_stress` gives the stresses and ratios for output.
//
// Conventions (docs/BONDS_CLUMPS.md has the derivations and the reasons):
//  * n is the unit normal from particle i to particle j. Every "relative" quantity is j relative
//    to i; every load is written on j and the opposite force/moment acts on i (§3.1 of anchors).
//  * F_n > 0 is COMPRESSIVE (PFC sign). The tensile stress σ = −F_n/A + |M_s| R̄/I is therefore
//    positive in tension, as the break test σ ≥ σ_c needs.
//  * Units (audit convention 5): k_n, k_s are point stiffnesses in N/m (force per displacement),
//    R̄ = l·min(r_i, r_j), A = πR̄², I = πR̄⁴/4, J = πR̄⁴/2, σ_c and τ_c in Pa on A; the moment
//    stiffnesses are the Potyondy–Cundall ones with k̄ = k/A:
//        bending   k̄_n I = k_n R̄²/4  [N·m/rad],   twisting  k̄_s J = k_s R̄²/2  [N·m/rad].
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>

#include "dem/vec3.hpp"

// The per-contact functions below are forced inline: GCC otherwise keeps step_bond out of line
// in a large force loop, which was slower (tests/bonds/bench_bond_step.cpp; bench/RESULTS.md,
// "Figures behind the code's design").
#if defined(__GNUC__)
#define THIXODEM_BOND_INLINE [[gnu::always_inline]] inline
#else
#define THIXODEM_BOND_INLINE inline
#endif

namespace thixodem::dem {

// Material law shared by all bonds of one kind. k_n, k_s change every macro step (Eqs 16-17:
// k_nt = k_n0 + (N_fa/N) Δk_n, k_st = k_s0 + (N_fa/N) Δk_s); use set_bond_stiffness for that.
struct BondLaw {
  double k_n = 0.0;                 // normal point stiffness, N/m (Table 4 k_n0..., convention 5)
  double k_s = 0.0;                 // shear point stiffness, N/m
  double sigma_c = 0.0;             // tensile strength, Pa (Table 4: 550); +inf = never breaks
  double tau_c = 0.0;               // shear strength, Pa (Table 4: 22); +inf = never breaks
  double radius_coefficient = 0.5;  // l in R̄ = l·min(r_i, r_j) (Table 4: 0.5)
};

enum class BondStatus : std::uint8_t { intact = 0, broken = 1 };

// Which criterion fired; bit flags so that a simultaneous break reports both.
enum class BreakMode : std::uint8_t { none = 0, tensile = 1, shear = 2, tensile_and_shear = 3 };

std::string_view to_string(BreakMode mode) noexcept;

struct BondState {
  // What the per-step law and the break test read and write comes first (one contiguous block
  // of 114 B instead of fields spread over the whole 152 B: less memory traffic per bond).
  double F_n = 0.0;             // N, > 0 compressive, along n on j
  Vec3 F_s = Vec3::Zero();      // N, shear force on j, ⊥ n
  double M_n = 0.0;             // N·m, twisting moment on j, along n
  Vec3 M_s = Vec3::Zero();      // N·m, bending moment on j, ⊥ n
  Vec3 normal = Vec3::UnitX();  // n at the last update (unit)
  double radius = 0.0;  // R̄ = l·min(r_i, r_j), m
  double area = 0.0;    // A = πR̄², m²
  std::uint32_t i = 0;  // the pair (n points from i to j): persistent ids, or indices the engine
                        // remaps when it renumbers particles (StepExtension::on_reorder)
  std::uint32_t j = 0;
  BondStatus status = BondStatus::intact;
  BreakMode break_mode = BreakMode::none;
  double I = 0.0;       // πR̄⁴/4, m⁴ (second moment of area, bending)
  double J = 0.0;       // πR̄⁴/2, m⁴ (polar moment, twisting)
  double created_s = 0.0;
  double broken_s = 0.0;
};

// Kinematics of one step, supplied by the engine.
struct BondKinematics {
  Vec3 n;        // current unit normal, from i to j
  Vec3 v_rel;    // velocity of j relative to i at the contact point (contact_point_velocity)
  Vec3 omega_i;  // angular velocities, rad/s (world frame)
  Vec3 omega_j;
  double arm_i = 0.0;  // distance centre i → contact point along +n: r_i − δ/2, m
  double arm_j = 0.0;  // distance centre j → contact point along −n: r_j − δ/2, m
  double dt = 0.0;     // s
};

// Loads of one bond this step. The force on i is −force_j. Torques are about each particle's
// own centre and already include the lever arm of the shear force at the contact point.
struct BondLoad {
  Vec3 force_j;
  Vec3 torque_i;
  Vec3 torque_j;
};

struct BondStress {
  double sigma = 0.0;        // max tensile stress, Pa (tension positive)
  double tau = 0.0;          // max shear stress, Pa
  double sigma_ratio = 0.0;  // σ/σ_c
  double tau_ratio = 0.0;    // τ/τ_c
  BreakMode mode = BreakMode::none;
};

// What set_bond_stiffness does to the stored forces and moments.
enum class StoredLoadPolicy : std::uint8_t {
  keep,     // default: stored loads unchanged, new stiffness applies to later increments
  rescale,  // F_n, F_s, M_s scaled by k_n'/k_n or k_s'/k_s as the total-form law would give
  reset     // zero them (bond becomes stress-free at the current configuration)
};

// Throws std::invalid_argument on non-positive or non-finite stiffness, non-positive strength
// or l outside (0, 1].
void check_bond_law(const BondLaw& law);

// Bond geometry of convention 5 for radii r_i, r_j (m).
struct BondGeometry {
  double radius, area, I, J;
};
BondGeometry bond_geometry(double r_i, double r_j, double radius_coefficient);

// A stress-free bond between i and j whose contact normal is n (unit, i → j) at time t_s.
// Throws std::invalid_argument on non-positive radii or a non-unit normal.
BondState create_bond(std::uint32_t i, std::uint32_t j, double r_i, double r_j, const Vec3& n,
                      double t_s, const BondLaw& law);

// Eqs 16-17 at a macro step: set law.k_n, law.k_s (all bonds of this law), treating the stored
// loads of `bonds` as `policy` says (keep by default).
void set_bond_stiffness(BondLaw& law, std::span<BondState> bonds, double k_n, double k_s,
                        StoredLoadPolicy policy = StoredLoadPolicy::keep);

// Point stiffnesses of the four springs (convention 5).
inline double bending_stiffness(const BondState& b, const BondLaw& law) noexcept {
  return 0.25 * law.k_n * b.radius * b.radius;  // k̄_n I = (k_n/A)(πR̄⁴/4)
}
inline double twisting_stiffness(const BondState& b, const BondLaw& law) noexcept {
  return 0.5 * law.k_s * b.radius * b.radius;  // k̄_s J = (k_s/A)(πR̄⁴/2)
}

// Velocity of j relative to i at the contact point x_c = x_i + arm_i n = x_j − arm_j n.
THIXODEM_BOND_INLINE Vec3 contact_point_velocity(const Vec3& v_i, const Vec3& v_j,
                                                 const Vec3& omega_i, const Vec3& omega_j,
                                                 const Vec3& n, double arm_i,
                                                 double arm_j) noexcept {
  return (v_j - arm_j * omega_j.cross(n)) - (v_i + arm_i * omega_i.cross(n));
}

// Rotate the stored in-plane vectors a and b (⊥ n_old) with the contact plane: the minimal
// rotation taking n_old to n_new (axis n_old × n_new) followed by a rotation about n_new by
// `twist` rad (the pair's mean spin about n over the step). Both are applied at once as one
// unnormalised quaternion q = q_twist ⊗ q_min with
//   q_min   = (1 + c, k),  c = n_old·n_new, k = n_old × n_new   (exact: takes n_old to n_new)
//   q_twist = (1, t n_new), t = twist/2                          (Cayley: angle 2·atan(twist/2),
//                                                                  third-order accurate)
// and v' = v + s (w (u × v) + u × (u × v)), s = 2/|q|² = 1/((1 + c)(1 + t²)). The result is an
// exact rotation (magnitudes kept, in-plane vectors stay in the plane up to rounding), costs one
// division and no sin/cos; it degenerates only if the normal flips by 180° in one step.
THIXODEM_BOND_INLINE void rotate_with_contact_plane(Vec3& a, Vec3& b, const Vec3& n_old,
                                                    const Vec3& n_new, double twist) noexcept {
  const Vec3 k = n_old.cross(n_new);
  const double one_plus_c = 1.0 + n_old.dot(n_new);
  const double t = 0.5 * twist;
  // q_twist ⊗ q_min = (1·(1+c) − t n·k, (1+c) t n + k + t n × k), and n_new·k = 0.
  const double w = one_plus_c;
  const Vec3 u = k + t * (one_plus_c * n_new + n_new.cross(k));
  const double s = 1.0 / (one_plus_c * (1.0 + t * t));
  const Vec3 ua = u.cross(a);
  const Vec3 ub = u.cross(b);
  a += s * (w * ua + u.cross(ua));
  b += s * (w * ub + u.cross(ub));
}

// One time step of an intact bond (Potyondy & Cundall 2004 Eqs 5-8, incremental):
//   rotate F_s, M_s with the contact plane; then with ΔU = v_rel dt, Δθ = (ω_j − ω_i) dt
//   F_n −= k_n ΔU·n          (separation lowers the compressive force)
//   F_s −= k_s ΔU_s          (ΔU_s = in-plane part of ΔU)
//   M_n −= k_s R̄²/2 Δθ·n     (twisting)
//   M_s −= k_n R̄²/4 Δθ_s     (bending)
// Returns the loads: on j the force F_n n + F_s and the torque M_n n + M_s + (−arm_j n) × F_s;
// on i the force −(F_n n + F_s) and the torque −(M_n n + M_s) + (arm_i n) × (−F_s).
// v_rel should be the velocity that carried the particles over the last step (v at n+½ in a
// leapfrog/velocity-Verlet engine) so that ΔU is the true displacement increment.
// A broken bond returns zero loads and is not updated.
THIXODEM_BOND_INLINE BondLoad step_bond(BondState& b, const BondLaw& law,
                                        const BondKinematics& kin) noexcept {
  if (b.status != BondStatus::intact) {
    return {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  }
  const Vec3& n = kin.n;
  // Mean spin about the mid-step normal: second-order accurate rotation of the contact plane.
  const double twist = 0.25 * (kin.omega_i + kin.omega_j).dot(b.normal + n) * kin.dt;
  rotate_with_contact_plane(b.F_s, b.M_s, b.normal, n, twist);
  b.normal = n;

  const double vn = kin.v_rel.dot(n);
  const Vec3 du_s = (kin.v_rel - vn * n) * kin.dt;
  const Vec3 dtheta = (kin.omega_j - kin.omega_i) * kin.dt;
  const double dtheta_n = dtheta.dot(n);
  const double R2 = b.radius * b.radius;

  b.F_n -= law.k_n * vn * kin.dt;
  b.F_s -= law.k_s * du_s;
  b.M_n -= 0.5 * law.k_s * R2 * dtheta_n;
  b.M_s -= 0.25 * law.k_n * R2 * (dtheta - dtheta_n * n);

  const Vec3 moment_j = b.M_n * n + b.M_s;
  const Vec3 n_cross_Fs = n.cross(b.F_s);
  return {b.F_n * n + b.F_s, -moment_j - kin.arm_i * n_cross_Fs, moment_j - kin.arm_j * n_cross_Fs};
}

// Break test of every step, without a division. With R̄/I = 4/(A R̄) and R̄/J = 2/(A R̄) the two
// criteria below, multiplied by A R̄ > 0, read
//   σ ≥ σ_c  ⟺  −F_n R̄ + 4|M_s| ≥ σ_c A R̄        τ ≥ τ_c  ⟺  |F_s| R̄ + 2|M_n| ≥ τ_c A R̄.
// An infinite strength never fires.
THIXODEM_BOND_INLINE BreakMode bond_break_mode(const BondState& b, const BondLaw& law) noexcept {
  const double AR = b.area * b.radius;
  const bool tensile = -b.F_n * b.radius + 4.0 * b.M_s.norm() >= law.sigma_c * AR;
  const bool shear = b.F_s.norm() * b.radius + 2.0 * std::abs(b.M_n) >= law.tau_c * AR;
  return static_cast<BreakMode>((tensile ? 1U : 0U) | (shear ? 2U : 0U));
}

// Maximum stresses on the bond cross-section (Potyondy & Cundall 2004 Eq 9), for output:
//   σ = −F_n/A + |M_s| R̄/I  (tension positive) ≥ σ_c  → tensile break
//   τ = |F_s|/A + |M_n| R̄/J                    ≥ τ_c  → shear break
// `mode` is bond_break_mode's verdict, so both functions always agree.
inline BondStress bond_stress(const BondState& b, const BondLaw& law) noexcept {
  BondStress s;
  s.sigma = -b.F_n / b.area + b.M_s.norm() * b.radius / b.I;
  s.tau = b.F_s.norm() / b.area + std::abs(b.M_n) * b.radius / b.J;
  s.sigma_ratio = s.sigma / law.sigma_c;
  s.tau_ratio = s.tau / law.tau_c;
  s.mode = bond_break_mode(b, law);
  return s;
}

// Apply a (queued) break: the bond is marked broken at time t_s with the criterion that fired,
// its stored loads are zeroed, and step_bond returns zero from now on; the engine then treats
// the pair with the viscous damping contact law (paper §2.1).
inline void mark_broken(BondState& b, BreakMode mode, double t_s) noexcept {
  b.status = BondStatus::broken;
  b.break_mode = mode;
  b.broken_s = t_s;
  b.F_n = 0.0;
  b.F_s.setZero();
  b.M_n = 0.0;
  b.M_s.setZero();
}

// Upper bound of the highest natural angular frequency of a bonded pair, rad/s, for the time
// step (undamped velocity Verlet is stable for dt < 2/ω_max; add the contact springs acting in
// parallel to k_n, k_s when the pair also touches). The normal and the twisting springs act on
// decoupled coordinates; the shear and bending springs share the in-plane block, bounded by the
// sum of their rank-one contributions:
//   ω² ≤ max( k_n/m*,  K_t (1/I_i + 1/I_j),
//             k_s (1/m* + a_i²/I_i + a_j²/I_j) + K_b (1/I_i + 1/I_j) )
// with masses m (kg), moments of inertia I (kg·m²) and lever arms a (m) of the two particles.
double bond_max_angular_frequency(const BondState& b, const BondLaw& law, double m_i, double m_j,
                                  double I_i, double I_j, double arm_i, double arm_j);

// Elastic energy stored in the four springs, J (for energy bookkeeping).
inline double bond_elastic_energy(const BondState& b, const BondLaw& law) noexcept {
  if (b.status != BondStatus::intact) return 0.0;
  return 0.5 * (b.F_n * b.F_n / law.k_n + b.F_s.squaredNorm() / law.k_s +
                b.M_n * b.M_n / twisting_stiffness(b, law) +
                b.M_s.squaredNorm() / bending_stiffness(b, law));
}

}  // namespace thixodem::dem
