#pragma once
// The contact pass over one particle range: every listed pair and particle–wall candidate of
// the range's particles, the law chosen per pair state, the loads scattered into the range's
// force buffer. World::contact_pass (dem/contact_pass.cpp) sets up PassData and runs one range
// per thread; this header holds the range kernel as a template on the bonded-pair policy
// (dem/pair_laws.hpp), so that the policy of a bonded law is inlined into the loop while the
// engine core knows only the BondedLaw interface (dem/bonded_law.hpp): the plain pass
// instantiates pass_range<NoBondedLaw> in contact_pass.cpp, a bonded law instantiates
// pass_range<its policy> in its own translation unit and hands the engine that instantiation
// as a RangeKernel (one function pointer per step, never a call per contact).
//
// No allocation, no virtual call, no shared write: range r is walked by one thread and
// scatters into force buffer r (loads on partners outside the range into its ghost tail, slot
// load_j[e]) and wall accumulators r. A half list visits each pair once.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "dem/contact_law_rolling.hpp"
#include "dem/contact_law_viscous.hpp"
#include "dem/pair_laws.hpp"
#include "dem/pair_list.hpp"
#include "dem/vec3.hpp"
#include "dem/wall_state.hpp"

namespace thixodem::dem {

struct PassData {
  const Vec3* x;
  const Vec3* v;
  const Vec3* w;
  const double* r;
  const double* m;
  const double* sqrt_m_eff;
  const std::uint32_t* pair_offset;
  const std::uint32_t* pair_j;
  const std::uint32_t* load_j;  // where the partner's loads go: pair_j, or N + ghost slot
  const PairState* pair_state;
  const std::int32_t* pair_slot;
  std::uint8_t* pair_touch;
  Vec3* pair_xi;
  Vec3* pair_roll;
  const std::uint32_t* wall_offset;
  const std::uint32_t* wall_element;
  std::uint8_t* wall_touch;
  Vec3* wall_xi;
  Vec3* wall_roll;
  const WallElementWorld* elements;
  const WallSetState* sets;
  ViscousCoefficients pp;
  double dt;
};

// Per-thread scratch of one block's candidate contacts (structure of arrays, L1-resident).
struct ContactScratch {
  double *nx, *ny, *nz, *vx, *vy, *vz, *delta, *dist, *arm_i, *arm_j;
  ContactScratch(double* base, std::size_t n)
      : nx(base), ny(base + n), nz(base + 2 * n), vx(base + 3 * n), vy(base + 4 * n),
        vz(base + 5 * n), delta(base + 6 * n), dist(base + 7 * n), arm_i(base + 8 * n),
        arm_j(base + 9 * n) {}
};

struct PassAccum {
  ContactScratch* scratch;
  Vec3* wall_force;
  Vec3* wall_torque;
  double* wall_power;
  std::uint32_t* wall_count;
  std::uint32_t* candidates;       // scratch: touching entries of one block
  std::uint32_t* candidate_owner;  // their owners
};

// The rolling moment on i of listed pair e (i, j) in contact with normal force f_n
// (dem/contact_law_rolling.hpp); −(mx, my, mz) acts on j.
inline void pair_rolling_moment(const PassData& d, std::uint32_t e, std::uint32_t i, std::uint32_t j,
                                double nx, double ny, double nz, double f_n, bool touching_before,
                                double& mx, double& my, double& mz) {
  const double ri = d.r[i], rj = d.r[j];
  const Vec3& wi = d.w[i];
  const Vec3& wj = d.w[j];
  rolling_resistance(nx, ny, nz, wi.x() - wj.x(), wi.y() - wj.y(), wi.z() - wj.z(), ri * rj / (ri + rj),
                     rolling_inertia(d.m[i], ri, d.m[j], rj), f_n, d.pp, d.dt, touching_before,
                     d.pair_roll[e].data(), mx, my, mz);
}

// Particles are processed in blocks: sweep 1 collects the touching pairs of a whole block
// (branch-free), sweep 2 computes their geometry in one flat loop of short independent
// iterations (the out-of-order core overlaps the sqrt/div chains of consecutive contacts),
// sweep 3 applies the law and scatters the loads. A per-particle inner loop over its few
// contacts exposes those chains instead, and was slower (bench/RESULTS.md, "Figures behind the
// code's design": contact pass in blocks).
inline constexpr std::size_t kBlock = 64;

template <class Policy>
void pass_range(const PassData& d, std::size_t begin, std::size_t end, Vec3* F, Vec3* T,
                PassAccum& acc, const Policy& bonded, int buffer) {
  constexpr int max_shell = 8;  // shell contacts remembered per particle for de-duplication
  std::uint32_t* const cand = acc.candidates;
  std::uint32_t* const cand_i = acc.candidate_owner;
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t b1 = std::min(end, b0 + kBlock);
    // Sweep 1, branch-free: which listed pairs touch now (touching or not is unpredictable in
    // a packing; a branch per entry would mispredict about half the time). The touching flags
    // are updated here; the previous flag rides along in bit 31 of the candidate.
    std::uint32_t nc = 0;
    for (std::size_t i = b0; i < b1; ++i) {
      const Vec3 xi = d.x[i];
      const double ri = d.r[i];
      const std::uint32_t e_begin = d.pair_offset[i], e_end = d.pair_offset[i + 1];
      for (std::uint32_t e = e_begin; e < e_end; ++e) {
        const std::uint32_t j = d.pair_j[e];
        const double rs = ri + d.r[j];
        const bool touch = (d.x[j] - xi).squaredNorm() < rs * rs;
        bool keep = touch;
        if constexpr (Policy::active) keep = keep || d.pair_state[e] == PairState::bonded;
        const std::uint32_t prev = d.pair_touch[e];
        d.pair_touch[e] = static_cast<std::uint8_t>(touch);
        cand[nc] = e | (prev << 31);
        cand_i[nc] = static_cast<std::uint32_t>(i);
        nc += keep ? 1U : 0U;
      }
    }
    // Sweep 2: geometry and relative velocity of every candidate, into the block scratch
    // (short independent iterations: the square roots and divisions of many contacts overlap).
    ContactScratch& g = *acc.scratch;
    for (std::uint32_t c = 0; c < nc; ++c) {
      const std::uint32_t e = cand[c] & 0x7FFFFFFFU;
      const std::uint32_t i = cand_i[c];
      const std::uint32_t j = d.pair_j[e];
      const Vec3& xi = d.x[i];
      const Vec3& xj = d.x[j];
      const double dxx = xj.x() - xi.x(), dxy = xj.y() - xi.y(), dxz = xj.z() - xi.z();
      const double ri = d.r[i], rj = d.r[j];
      const double dist = std::sqrt(dxx * dxx + dxy * dxy + dxz * dxz);
      const double inv = 1.0 / dist;
      const double nx = dxx * inv, ny = dxy * inv, nz = dxz * inv;
      const double delta = ri + rj - dist;
      const double arm_i = ri - 0.5 * delta;
      const double arm_j = rj - 0.5 * delta;
      const Vec3& vi = d.v[i];
      const Vec3& vj = d.v[j];
      const Vec3& wi = d.w[i];
      const Vec3& wj = d.w[j];
      // v_rel = (v_j − v_i) − (arm_i ω_i + arm_j ω_j) × n
      const double ax = arm_i * wi.x() + arm_j * wj.x();
      const double ay = arm_i * wi.y() + arm_j * wj.y();
      const double az = arm_i * wi.z() + arm_j * wj.z();
      g.nx[c] = nx;
      g.ny[c] = ny;
      g.nz[c] = nz;
      g.vx[c] = vj.x() - vi.x() - (ay * nz - az * ny);
      g.vy[c] = vj.y() - vi.y() - (az * nx - ax * nz);
      g.vz[c] = vj.z() - vi.z() - (ax * ny - ay * nx);
      g.delta[c] = delta;
      g.dist[c] = dist;
      g.arm_i[c] = arm_i;
      g.arm_j[c] = arm_j;
    }
    // Sweep 3: the contact law of each pair state, and the scatter of the loads. Bonded pairs
    // are set aside for sweep 4: their candidate data are moved to the front of the block
    // scratch (position nb ≤ c, already consumed), so no extra scratch is needed.
    std::uint32_t nb = 0;
    for (std::uint32_t c = 0; c < nc; ++c) {
      const std::uint32_t e = cand[c] & 0x7FFFFFFFU;
      const bool touching_before = (cand[c] >> 31) != 0;
      const std::uint32_t i = cand_i[c];
      const std::uint32_t jl = d.load_j[e];  // the partner's load slot
      const PairState state = d.pair_state[e];
      if (state == PairState::same_clump) {
        d.pair_touch[e] = 0;
        continue;
      }
      const double nx = g.nx[c], ny = g.ny[c], nz = g.nz[c];
      const double delta = g.delta[c], arm_i = g.arm_i[c], arm_j = g.arm_j[c];
      if constexpr (Policy::active) {
        if (state == PairState::bonded) {
          const double vx = g.vx[c], vy = g.vy[c], vz = g.vz[c];
          cand[nb] = cand[c];
          cand_i[nb] = i;
          g.delta[nb] = delta;
          g.nx[nb] = nx;
          g.ny[nb] = ny;
          g.nz[nb] = nz;
          g.vx[nb] = vx;
          g.vy[nb] = vy;
          g.vz[nb] = vz;
          g.arm_i[nb] = arm_i;
          g.arm_j[nb] = arm_j;
          g.dist[nb] = g.dist[c];
          ++nb;
          continue;
        }
      }
      double f_n, ftx, fty, ftz;
      viscous_contact(nx, ny, nz, delta, g.vx[c], g.vy[c], g.vz[c], d.sqrt_m_eff[e], d.pp, d.dt,
                      touching_before, d.pair_xi[e].data(), f_n, ftx, fty, ftz);
      const double fjx = f_n * nx + ftx;
      const double fjy = f_n * ny + fty;
      const double fjz = f_n * nz + ftz;
      // torques: T_i = −arm_i n × F_t, T_j = −arm_j n × F_t
      const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
      double tjx = -arm_j * cx;
      double tjy = -arm_j * cy;
      double tjz = -arm_j * cz;
      double tix = -arm_i * cx;
      double tiy = -arm_i * cy;
      double tiz = -arm_i * cz;
      if (d.pp.mu_r > 0.0) {  // the same for every pair of a run: a branch always predicted
        double mx, my, mz;
        pair_rolling_moment(d, e, i, d.pair_j[e], nx, ny, nz, f_n, touching_before, mx, my, mz);
        tix += mx;
        tiy += my;
        tiz += mz;
        tjx -= mx;
        tjy -= my;
        tjz -= mz;
      }
      Vec3& Fj = F[jl];
      Fj.x() += fjx;
      Fj.y() += fjy;
      Fj.z() += fjz;
      Vec3& Tj = T[jl];
      Tj.x() += tjx;
      Tj.y() += tjy;
      Tj.z() += tjz;
      Vec3& Fi = F[i];
      Fi.x() -= fjx;
      Fi.y() -= fjy;
      Fi.z() -= fjz;
      Vec3& Ti = T[i];
      Ti.x() += tix;
      Ti.y() += tiy;
      Ti.z() += tiz;
    }
    // Sweep 4: the bonded pairs of the block: the viscous contact exactly when a dispersed
    // pair would get it (touching by sweep 1's test: PFC 2004, the bond acts in parallel with
    // the contact springs), plus the bond law every step, touching or not, from the geometry of
    // sweep 2; one scatter for both. Its own loop, so that the bond law's many live values do
    // not crowd the dispersed pairs' loop (inlined into sweep 3 they spilled its registers:
    // bench/RESULTS.md, "Figures behind the code's design": bonded pairs in their own sweep).
    if constexpr (Policy::active) {
      for (std::uint32_t c = 0; c < nb; ++c) {
        const std::uint32_t e = cand[c] & 0x7FFFFFFFU;
        const bool touching_before = (cand[c] >> 31) != 0;
        const std::uint32_t i = cand_i[c];
        const std::uint32_t j = d.pair_j[e];
        const double nx = g.nx[c], ny = g.ny[c], nz = g.nz[c];
        const double arm_i = g.arm_i[c], arm_j = g.arm_j[c];
        PairLoad load;
        if (d.pair_touch[e]) {
          double f_n, ftx, fty, ftz;
          viscous_contact(nx, ny, nz, g.delta[c], g.vx[c], g.vy[c], g.vz[c], d.sqrt_m_eff[e], d.pp,
                          d.dt, touching_before, d.pair_xi[e].data(), f_n, ftx, fty, ftz);
          const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
          load.force_j = Vec3(f_n * nx + ftx, f_n * ny + fty, f_n * nz + ftz);
          load.torque_j = Vec3(-arm_j * cx, -arm_j * cy, -arm_j * cz);
          load.torque_i = Vec3(-arm_i * cx, -arm_i * cy, -arm_i * cz);
          if (d.pp.mu_r > 0.0) {
            Vec3 M;
            pair_rolling_moment(d, e, i, j, nx, ny, nz, f_n, touching_before, M.x(), M.y(), M.z());
            load.torque_i += M;
            load.torque_j -= M;
          }
        }
        PairKinematics k;
        k.i = i;
        k.j = j;
        k.n = Vec3(nx, ny, nz);
        k.distance = g.dist[c];
        k.overlap = g.delta[c];
        k.arm_i = arm_i;
        k.arm_j = arm_j;
        k.omega_i = d.w[i];
        k.omega_j = d.w[j];
        k.v_rel = Vec3(g.vx[c], g.vy[c], g.vz[c]);
        k.dt = d.dt;
        bonded.apply(d.pair_slot[e], k, buffer, load);
        const std::uint32_t jl = d.load_j[e];
        F[jl] += load.force_j;
        F[i] -= load.force_j;
        T[jl] += load.torque_j;
        T[i] += load.torque_i;
      }
    }
    for (std::size_t i = b0; i < b1; ++i) {
      if (d.wall_offset[i] == d.wall_offset[i + 1]) continue;  // most particles: no wall near
      const Vec3 xi = d.x[i];
      const Vec3 vi = d.v[i];
      const Vec3 wi = d.w[i];
      const double ri = d.r[i];
      Vec3 fi = Vec3::Zero();
      Vec3 ti = Vec3::Zero();
    // walls
    const std::uint32_t w_end = d.wall_offset[i + 1];
    int n_shell = 0;
    Vec3 shell_point[max_shell];
    std::uint32_t shell_set[max_shell];
    for (std::uint32_t e = d.wall_offset[i]; e < w_end; ++e) {
      const WallElementWorld& el = d.elements[d.wall_element[e]];
      const WallSetState& s = d.sets[el.set];
      Vec3 cp, n;
      double dist;
      if (el.kind == WallElementKind::plane) {  // the common case, inlined
        dist = (xi - el.a).dot(el.b);
        n = el.b;
        cp = xi - dist * el.b;
      } else if (!(el.kind == WallElementKind::profile_segment &&
                   cylinder_band_closest_point(el, s, xi, cp, n, dist))) {  // inlined too
        wall_closest_point_general(el, s, xi, cp, n, dist);
      }
      const double delta = ri - dist;
      bool skip = !(delta > 0.0);
      if (!skip && el.kind != WallElementKind::plane) {
        // a convex edge/vertex shared by two elements of one set: count the contact once
        const double tol2 = 1e-18 * ri * ri;
        for (int q = 0; q < n_shell; ++q)
          if (shell_set[q] == el.set && (shell_point[q] - cp).squaredNorm() <= tol2) {
            skip = true;
            break;
          }
        if (!skip && n_shell < max_shell) {
          shell_point[n_shell] = cp;
          shell_set[n_shell] = el.set;
          ++n_shell;
        }
      }
      if (skip) {
        if (d.wall_touch[e]) {
          d.wall_touch[e] = 0;
          d.wall_xi[e].setZero();
          d.wall_roll[e].setZero();
        }
        continue;
      }
      const double arm = dist > 0.0 ? dist : 0.0;
      const Vec3 vw = s.surface_velocity(cp);
      const Vec3 v_rel = vi - arm * wi.cross(n) - vw;
      const bool wall_before = d.wall_touch[e] != 0;
      const ViscousForce vf = viscous_contact(n, delta, v_rel, std::sqrt(d.m[i]), s.coeffs, d.dt,
                                              wall_before, d.wall_xi[e]);
      d.wall_touch[e] = 1;
      const Vec3 f = vf.f_n * n + vf.f_t;  // on the particle
      fi += f;
      ti -= arm * n.cross(vf.f_t);
      acc.wall_force[el.set] -= f;
      acc.wall_torque[el.set] -= (cp - s.axis_point).cross(f);
      acc.wall_power[el.set] += f.dot(vw);
      if (s.coeffs.mu_r > 0.0) {
        // the particle is body i of the rolling law, the wall body j (n from the wall to the
        // particle reversed: the law needs only n's line, w_r is the same for ±n)
        Vec3 M;
        const Vec3 wr = wi - s.omega_vec;
        rolling_resistance(n.x(), n.y(), n.z(), wr.x(), wr.y(), wr.z(), ri,
                           rolling_inertia(d.m[i], ri, 0.0, 0.0), vf.f_n, s.coeffs, d.dt,
                           wall_before, d.wall_roll[e].data(), M.x(), M.y(), M.z());
        ti += M;
        acc.wall_torque[el.set] -= M;           // a couple: the same about any point
        acc.wall_power[el.set] += M.dot(s.omega_vec);  // the wall's work through the moment
      }
      ++acc.wall_count[el.set];
    }
      F[i] += fi;
      T[i] += ti;
    }
  }
}


// A range of the pass with the bonded policy `Policy` (its per-step state behind `policy`).
using RangeKernel = void (*)(const PassData& d, std::size_t begin, std::size_t end, Vec3* F,
                             Vec3* T, PassAccum& acc, const void* policy, int buffer);

template <class Policy>
void bonded_range_kernel(const PassData& d, std::size_t begin, std::size_t end, Vec3* F, Vec3* T,
                         PassAccum& acc, const void* policy, int buffer) {
  pass_range(d, begin, end, F, T, acc, *static_cast<const Policy*>(policy), buffer);
}

}  // namespace thixodem::dem
