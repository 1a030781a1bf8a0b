// Bonded / unbonded speed of the standard bench scene (not a test: a measurement driver).
//
//   bench_bonded_scene [threads=1] [settle_steps=5000] [steps=1000] [rounds=3] [breakable=0]
//
// Builds the standard scene (bench/support/standard_scene.hpp: 5903 spheres in the beaker), settles it
// unbonded, then alternates, `rounds` times: `steps` steps unbonded, bond every touching pair
// (bond_all_touching_pairs), `steps` steps bonded, delete every bond. Reports particle-steps/s
// of each phase (median over rounds) and their ratio. Bond law: Table 4 series 1 stiffness
// (k_n 1000, k_s 400 N/m, l 0.5); strengths +∞ by default so that every contact stays bonded
// while timed (the break test still runs every step), or σ_c 550, τ_c 22 Pa with breakable=1.
// The bonds are evaluated inside the engine's contact pass (World::set_bonded_law). Times are process CPU seconds (std::clock), which a
// shared machine disturbs less than the wall clock; the Δt of the scene (1e-4 s) is kept
// (dt/dt_crit with the bonds 0.68: stable).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <limits>
#include <vector>

#include "dem/bond_network.hpp"
#include "bench/support/bonding.hpp"
#include "bench/support/standard_scene.hpp"

using namespace thixodem::dem;
using namespace thixodem::bench;

namespace {
double seconds_for(World& w, std::uint64_t steps) {
  const std::clock_t c0 = std::clock();
  w.advance(steps);
  return static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 1;
  const std::uint64_t settle = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 5000;
  const std::uint64_t steps = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1000;
  const int rounds = argc > 4 ? std::atoi(argv[4]) : 3;
  const bool breakable = argc > 5 && std::atoi(argv[5]) != 0;

  StandardScene scene;
  World w(standard_config(scene, threads), scene.contact, scene.contact);
  populate_standard_world(w, scene);
  const double inf = std::numeric_limits<double>::infinity();
  BondNetwork net(BondLaw{1000.0, 400.0, breakable ? 550.0 : inf, breakable ? 22.0 : inf, 0.5});
  w.set_bonded_law(&net);
  w.initialize();
  const auto t0 = std::chrono::steady_clock::now();
  w.advance(settle);
  const double t_settle = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = static_cast<double>(w.particles().size());
  std::printf("particles %zu, threads %d, settle %llu steps in %.2f s (%.3g particle-steps/s)\n",
              w.particles().size(), w.threads(), static_cast<unsigned long long>(settle), t_settle,
              n * static_cast<double>(settle) / t_settle);

  std::vector<double> unbonded, bonded, ratios;
  for (int r = 0; r < rounds; ++r) {
    const double tu = seconds_for(w, steps);
    const std::size_t created = bond_all_touching_pairs(w, net);
    const std::size_t log0 = net.break_log().size();
    const double dt_ratio = net.time_step_ratio(w);
    const double tb = seconds_for(w, steps);
    const std::size_t broken = net.break_log().size() - log0;
    const double su = n * static_cast<double>(steps) / tu, sb = n * static_cast<double>(steps) / tb;
    unbonded.push_back(su);
    bonded.push_back(sb);
    ratios.push_back(tb / tu);
    std::printf("round %d: unbonded %.3g, bonded %.3g particle-steps/s (time ratio %.3f); bonds %zu, "
                "broken while timed %zu, dt/dt_crit(bonds) %.3f\n",
                r, su, sb, tb / tu, created, broken, dt_ratio);
    std::vector<IdPair> all;
    for (const BondState& b : net.bonds()) all.push_back({w.particles().id[b.i], w.particles().id[b.j]});
    net.delete_bonds(w, all);
  }
  std::printf("{\"particles\": %zu, \"threads\": %d, \"steps\": %llu, "
              "\"unbonded_particle_steps_per_cpu_s\": %.4g, \"bonded_particle_steps_per_cpu_s\": %.4g, "
              "\"bonded_time_ratio_median\": %.4f, \"bonded_time_ratio_min\": %.4f, "
              "\"ratio_of_fastest\": %.4f}\n",
              w.particles().size(), w.threads(), static_cast<unsigned long long>(steps),
              median(unbonded), median(bonded), median(ratios),
              *std::min_element(ratios.begin(), ratios.end()),
              *std::max_element(unbonded.begin(), unbonded.end()) /
                  *std::max_element(bonded.begin(), bonded.end()));
  return 0;
}
