// The contact pass: every listed particle pair and particle–wall candidate, once per step.
// The hot loop of the engine. No allocation, no virtual call, no shared writes: range r
// (pass_begin_[r] .. pass_begin_[r+1], cut by World::partition_ranges at each rebuild and, with
// the measured balance, when the shares move) is walked by one thread (thread t takes ranges t,
// t + threads, ...) and scatters into force buffer r (loads on partners outside the range into
// its ghost tail) and wall accumulators r; after a barrier each range adds the ghost-tail loads
// of its particles; World::reduce_sweep reads each particle's own buffer. A half list visits
// each pair once.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "dem/bond_network.hpp"
#include "dem/pair_laws.hpp"
#include "dem/world.hpp"

namespace thixodem::dem {
namespace {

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
  const std::uint32_t* wall_offset;
  const std::uint32_t* wall_element;
  std::uint8_t* wall_touch;
  Vec3* wall_xi;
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

// Particles are processed in blocks: sweep 1 collects the touching pairs of a whole block
// (branch-free), sweep 2 computes their geometry in one flat loop of short independent
// iterations (the out-of-order core overlaps the sqrt/div chains of consecutive contacts),
// sweep 3 applies the law and scatters the loads. A per-particle inner loop over its ~2.6
// contacts exposes those chains instead: measured 1.33× slower (docs/DEM.md §8).
constexpr std::size_t kBlock = 64;

template <class BondedLaw>
void pass_range(const PassData& d, std::size_t begin, std::size_t end, Vec3* F, Vec3* T,
                PassAccum& acc, BondedLaw& bonded, int buffer) {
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
        if constexpr (BondedLaw::active) keep = keep || d.pair_state[e] == PairState::bonded;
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
      if constexpr (BondedLaw::active) {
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
      const double tjx = -arm_j * cx;
      const double tjy = -arm_j * cy;
      const double tjz = -arm_j * cz;
      const double tix = -arm_i * cx;
      const double tiy = -arm_i * cy;
      const double tiz = -arm_i * cz;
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
    // not crowd the dispersed pairs' loop (the bond law inlined into sweep 3 measured
    // 2.4-2.75x the unbonded step, docs/BONDS_CLUMPS.md §7.12).
    if constexpr (BondedLaw::active) {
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
        }
        PairKinematics k;
        k.i = i;
        k.j = j;
        k.n = Vec3(nx, ny, nz);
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
        }
        continue;
      }
      const double arm = dist > 0.0 ? dist : 0.0;
      const Vec3 vw = s.surface_velocity(cp);
      const Vec3 v_rel = vi - arm * wi.cross(n) - vw;
      const ViscousForce vf = viscous_contact(n, delta, v_rel, std::sqrt(d.m[i]), s.coeffs, d.dt,
                                              d.wall_touch[e] != 0, d.wall_xi[e]);
      d.wall_touch[e] = 1;
      const Vec3 f = vf.f_n * n + vf.f_t;  // on the particle
      fi += f;
      ti -= arm * n.cross(vf.f_t);
      acc.wall_force[el.set] -= f;
      acc.wall_torque[el.set] -= (cp - s.axis_point).cross(f);
      acc.wall_power[el.set] += f.dot(vw);
      ++acc.wall_count[el.set];
    }
      F[i] += fi;
      T[i] += ti;
    }
  }
}

}  // namespace

void World::contact_pass(double dt_increment) {
  PassData d;
  d.x = p_.x.data();
  d.v = p_.v.data();
  d.w = p_.omega.data();
  d.r = p_.radius.data();
  d.m = p_.mass.data();
  d.sqrt_m_eff = pairs_.sqrt_m_eff.data();
  d.pair_offset = pairs_.offset.data();
  d.pair_j = pairs_.j.data();
  d.load_j = threads_ > 1 ? load_j_.data() : pairs_.j.data();
  d.pair_state = pairs_.state.data();
  d.pair_slot = pairs_.law_slot.data();
  d.pair_touch = pairs_.touching.data();
  d.pair_xi = pairs_.xi.data();
  d.wall_offset = wall_contacts_.offset.data();
  d.wall_element = wall_contacts_.element.data();
  d.wall_touch = wall_contacts_.touching.data();
  d.wall_xi = wall_contacts_.xi.data();
  d.elements = elements_.data();
  d.sets = wall_state_.data();
  d.pp = pp_coeffs_;
  d.dt = dt_increment;
  const int nt = threads_;
  const std::size_t n = p_.size();
  const std::size_t n_sets = wall_defs_.size();
  // A parallel-bond network registered as an extension is evaluated inside this pass (one
  // dynamic_cast per extension per step, never per contact): its bookkeeping first, then the
  // BondPassPolicy instantiation of the pass. Without bonds the plain pass runs.
  BondPassPolicy bond_policy;
  bool with_bonds = false;
  for (StepExtension* e : extensions_)
    if (auto* net = dynamic_cast<BondNetwork*>(e); net && net->evaluated_in_contact_pass()) {
      bond_policy = net->begin_contact_pass(*this, nt);
      with_bonds = net->size() > 0;
      break;
    }
  // the measured balance times each range's pass (rebalance_ranges, world_lists.cpp)
  const bool timed = nt > 1 && config_.balance == RangeBalance::measured;
  if (timed)
    for (std::size_t r = 0; r < static_cast<std::size_t>(nt); ++r) balance_cost_[r] += range_cost_[r];
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
    const int nth = omp_get_num_threads();
    for (int r = t; r < nt; r += nth) {
      ThreadScratch& ts = thread_[static_cast<std::size_t>(r)];
      std::fill(ts.wall_force.begin(), ts.wall_force.end(), Vec3::Zero());
      std::fill(ts.wall_torque.begin(), ts.wall_torque.end(), Vec3::Zero());
      std::fill(ts.wall_power.begin(), ts.wall_power.end(), 0.0);
      std::fill(ts.wall_count.begin(), ts.wall_count.end(), 0U);
      PassAccum acc;
      acc.wall_force = ts.wall_force.data();
      acc.wall_torque = ts.wall_torque.data();
      acc.wall_power = ts.wall_power.data();
      acc.wall_count = ts.wall_count.data();
      const std::size_t need = kBlock * pairs_.max_per_particle;
      if (ts.candidates.size() < need) {
        ts.candidates.resize(need);
        ts.candidate_owner.resize(need);
        ts.geometry.resize(10 * need);
      }
      ContactScratch scratch(ts.geometry.data(), ts.candidates.size());
      acc.scratch = &scratch;
      acc.candidates = ts.candidates.data();
      acc.candidate_owner = ts.candidate_owner.data();
      const std::size_t begin = pass_begin_[static_cast<std::size_t>(r)];
      const std::size_t end = pass_begin_[static_cast<std::size_t>(r) + 1];
      Vec3* const F = buffers_.force[static_cast<std::size_t>(r)].data();
      Vec3* const T = buffers_.torque[static_cast<std::size_t>(r)].data();
      // the ghost tail (loads on partners in other ranges, one slot each) starts from zero;
      // cleared here by its writer, so its lines stay in this core's cache
      const std::size_t n_ghosts = ghost_[static_cast<std::size_t>(r)].size();
      std::fill(F + n, F + n + n_ghosts, Vec3::Zero());
      std::fill(T + n, T + n + n_ghosts, Vec3::Zero());
      const double t0 = timed ? omp_get_wtime() : 0.0;
      if (with_bonds) {
        pass_range(d, begin, end, F, T, acc, bond_policy, r);
      } else {
        NoBondedLaw bonded;
        pass_range(d, begin, end, F, T, acc, bonded, r);
      }
      if (timed) balance_time_[static_cast<std::size_t>(r)] += omp_get_wtime() - t0;
    }
    if (nt > 1) {
#pragma omp barrier
      for (int r = t; r < nt; r += nth) pull_ghost_loads(r);
    }
  }
  // fixed-order reduction of the per-buffer results
  for (std::size_t k = 0; k < n_sets; ++k) {
    WallSetState& s = wall_state_[k];
    s.force.setZero();
    s.torque.setZero();
    s.power = 0.0;
    s.contacts = 0;
  }
  for (const ThreadScratch& ts : thread_) {
    for (std::size_t k = 0; k < n_sets; ++k) {
      WallSetState& s = wall_state_[k];
      s.force += ts.wall_force[k];
      s.torque += ts.wall_torque[k];
      s.power += ts.wall_power[k];
      s.contacts += ts.wall_count[k];
    }
  }
}

}  // namespace thixodem::dem
