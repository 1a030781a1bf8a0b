// Micro-benchmark (not a test): what a bond adds to the cost of one contact in a force loop.
// A packing-like contact list over particle arrays (positions, velocities, spins, forces,
// torques) is swept as an engine would: geometry and relative velocity from the particle arrays,
// the contact law, force/torque accumulation. "unbonded" runs a stand-in for the viscous damping
// contact (linear spring-dashpot, Coulomb slip, rotated tangential spring; anchors.md §3.1);
// "bonded" runs the same contact law plus step_bond + bond_break_mode in parallel (paper §2.1: the
// bond acts in parallel with the contact springs). Neighbour search and integration, which the
// engine adds to both, are left out, so the ratio printed is an upper bound for the engine's.
// Build: cmake --build <build> --target bench_bond_step; run the binary (about 2 s).
#include "dem/parallel_bond.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using Eigen::Vector3d;
using namespace thixodem::dem;

namespace {

struct Particles {
  std::vector<Vector3d> x, v, w, F, T;
  std::vector<double> r;
};

struct Contact {
  std::uint32_t i, j;
  Vector3d xi = Vector3d::Zero();  // tangential spring history of the viscous contact
};

inline Vector3d viscous_contact(Vector3d& xi, const Vector3d& n, const Vector3d& v_rel,
                                double overlap, double dt) {
  constexpr double k_n = 1000.0, k_s = 200.0, c_n = 0.01, c_s = 0.005, mu = 0.2;
  const double vn = v_rel.dot(n);
  const Vector3d vt = v_rel - vn * n;
  double fn = k_n * overlap - c_n * vn;
  fn = fn > 0.0 ? fn : 0.0;
  const double len = xi.norm();
  xi -= xi.dot(n) * n;
  const double len_new = xi.norm();
  if (len_new > 0.0) xi *= len / len_new;
  xi += vt * dt;
  Vector3d ft = -k_s * xi - c_s * vt;
  const double ft_norm = ft.norm();
  if (ft_norm > mu * fn && ft_norm > 0.0) {
    ft *= mu * fn / ft_norm;
    xi = -ft / k_s;
  }
  return fn * n + ft;
}

double sweep(Particles& p, std::vector<Contact>& contacts, std::vector<BondState>* bonds,
             const BondLaw& law, int sweeps, unsigned& breaks) {
  const double dt = 1e-5;
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < sweeps; ++s) {
    for (std::size_t c = 0; c < contacts.size(); ++c) {
      Contact& ct = contacts[c];
      const Vector3d d = p.x[ct.j] - p.x[ct.i];
      const double dist = d.norm();
      const Vector3d n = d / dist;
      const double overlap = p.r[ct.i] + p.r[ct.j] - dist;
      const double arm_i = p.r[ct.i] - 0.5 * overlap;
      const double arm_j = p.r[ct.j] - 0.5 * overlap;
      const Vector3d v_rel =
          contact_point_velocity(p.v[ct.i], p.v[ct.j], p.w[ct.i], p.w[ct.j], n, arm_i, arm_j);
      Vector3d F = viscous_contact(ct.xi, n, v_rel, overlap, dt);
      Vector3d Ti = (arm_i * n).cross(-F);
      Vector3d Tj = (-arm_j * n).cross(F);
      if (bonds != nullptr) {
        BondState& b = (*bonds)[c];
        const BondLoad load = step_bond(b, law, {n, v_rel, p.w[ct.i], p.w[ct.j], arm_i, arm_j, dt});
        breaks += bond_break_mode(b, law) != BreakMode::none ? 1U : 0U;
        F += load.force_j;
        Ti += load.torque_i;
        Tj += load.torque_j;
      }
      p.F[ct.j] += F;
      p.F[ct.i] -= F;
      p.T[ct.i] += Ti;
      p.T[ct.j] += Tj;
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() /
         (static_cast<double>(contacts.size()) * sweeps);
}

}  // namespace

int main(int argc, char** argv) {
  // 5903 particles (the bench scene's count) on a jittered cubic lattice, ~3 contacts each.
  const int side = 18;
  const double a = 4.0e-3;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Particles p;
  for (int ix = 0; ix < side; ++ix)
    for (int iy = 0; iy < side; ++iy)
      for (int iz = 0; iz < side; ++iz) {
        if (p.x.size() == 5903) break;
        p.x.emplace_back(a * ix + 1e-5 * u(rng), a * iy + 1e-5 * u(rng), a * iz + 1e-5 * u(rng));
        p.v.push_back(1e-3 * Vector3d(u(rng), u(rng), u(rng)));
        p.w.push_back(1e-1 * Vector3d(u(rng), u(rng), u(rng)));
        p.F.emplace_back(Vector3d::Zero());
        p.T.emplace_back(Vector3d::Zero());
        p.r.push_back(2.0e-3 + 1e-6);
      }
  const auto index = [&](int ix, int iy, int iz) { return (ix * side + iy) * side + iz; };
  std::vector<Contact> contacts;
  const int np = static_cast<int>(p.x.size());
  for (int ix = 0; ix < side; ++ix)
    for (int iy = 0; iy < side; ++iy)
      for (int iz = 0; iz < side; ++iz) {
        const int i = index(ix, iy, iz);
        const int nb[3] = {index(ix + 1, iy, iz), index(ix, iy + 1, iz), index(ix, iy, iz + 1)};
        const bool ok[3] = {ix + 1 < side, iy + 1 < side, iz + 1 < side};
        for (int k = 0; k < 3; ++k) {
          if (ok[k] && i < np && nb[k] < np) {
            contacts.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(nb[k])});
          }
        }
      }
  const BondLaw law{1000.0, 400.0, 550.0, 22.0, 0.5};
  std::vector<BondState> bonds;
  for (const Contact& c : contacts) {
    bonds.push_back(
        create_bond(c.i, c.j, p.r[c.i], p.r[c.j], (p.x[c.j] - p.x[c.i]).normalized(), 0.0, law));
  }
  unsigned breaks = 0;
  const int sweeps = argc > 1 ? std::atoi(argv[1]) : 400;
  // optional second argument: 1 = unbonded sweeps only, 2 = bonded only (for instruction
  // counting with valgrind --tool=callgrind, which is independent of the machine's load)
  const int only = argc > 2 ? std::atoi(argv[2]) : 0;
  if (only == 1 || only == 2) {
    const double ns = sweep(p, contacts, only == 2 ? &bonds : nullptr, law, sweeps, breaks);
    std::printf("{\"%s_ns_per_contact\": %.2f}\n", only == 2 ? "bonded" : "unbonded", ns);
    return 0;
  }
  (void)sweep(p, contacts, nullptr, law, 20, breaks);  // warm-up
  const double unbonded = sweep(p, contacts, nullptr, law, sweeps, breaks);
  const double bonded = sweep(p, contacts, &bonds, law, sweeps, breaks);
  const double unbonded2 = sweep(p, contacts, nullptr, law, sweeps, breaks);
  std::printf(
      "{\"particles\": %d, \"contacts\": %zu, \"unbonded_ns_per_contact\": %.2f, "
      "\"bonded_ns_per_contact\": %.2f, \"ratio\": %.2f, \"sizeof_BondState\": %zu, "
      "\"breaks\": %u, \"check\": %.3e}\n",
      np, contacts.size(), 0.5 * (unbonded + unbonded2), bonded,
      bonded / (0.5 * (unbonded + unbonded2)), sizeof(BondState), breaks,
      p.F[0].norm() + p.T[0].norm());
  return 0;
}
