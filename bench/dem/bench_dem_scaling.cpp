// bench_dem_scaling: the engine's cost per particle-step from 1e3 to 1e6 particles (the cost
// must grow as O(N)). The same local physics at every size: a loose random packing (solid
// fraction ~0.3, radii 1.5–3 mm, the benchmark's springs) 30 mm deep in a square box whose side
// grows with √N, falling and settling for `steps` steps of 1e-4 s (a bed 15 mm deep at rest).
// With the same work per particle, constant ns per particle-step means O(N).
//
//   bench_dem_scaling [--threads N] [--steps S] [--max N]      (prints a markdown table)
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "dem/packing.hpp"
#include "dem/walls.hpp"
#include "dem/world.hpp"

using namespace thixodem::dem;

int main(int argc, char** argv) {
  int threads = 1;
  long long steps = 1500;
  long long max_n = 1000000;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string arg = argv[a];
    if (arg == "--threads") threads = std::atoi(argv[a + 1]);
    else if (arg == "--steps") steps = std::atoll(argv[a + 1]);
    else if (arg == "--max") max_n = std::atoll(argv[a + 1]);
    else {
      std::fprintf(stderr, "usage: bench_dem_scaling [--threads N] [--steps S] [--max N]\n");
      return 2;
    }
  }
  std::printf("| particles | steps | threads | stepping wall s | ns / particle-step | particle-steps/s | "
              "list entries / particle | list builds | peak RSS MB |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  const double r_min = 1.5e-3, r_max = 3.0e-3, rho = 2897.0, phi = 0.3, depth = 0.03;
  const double v_mean = 4.0 / 3.0 * std::numbers::pi * (std::pow(r_max, 4) - std::pow(r_min, 4)) /
                        (4.0 * (r_max - r_min));
  for (long long n = 1000; n <= max_n; n *= 10) {
    const double side = std::sqrt(static_cast<double>(n) * v_mean / (phi * depth));
    const ContactParams p{1200.0, 200.0, 0.28, 0.0, 0.2};
    WorldConfig c;
    c.dt_s = 1e-4;
    c.skin_m = 1e-3;
    c.threads = threads;
    World w(c, p, p);
    PackingSpec spec;
    spec.count = static_cast<std::size_t>(n);
    spec.r_min = r_min;
    spec.r_max = r_max;
    spec.seed = 7;
    spec.region.box_min = Vec3(-0.5 * side, -0.5 * side, 0.0);
    spec.region.box_max = Vec3(0.5 * side, 0.5 * side, depth);
    for (const auto& s : random_loose_packing(spec)) w.add_particle(s.x, s.radius, rho);
    w.add_wall_set(make_plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    for (int k = 0; k < 4; ++k) {
      const double a = k * std::numbers::pi / 2;
      const Vec3 nrm(-std::cos(a), -std::sin(a), 0.0);
      w.add_wall_set(make_plane("side" + std::to_string(k), -0.5 * side * nrm, nrm));
    }
    w.initialize();
    const auto t0 = std::chrono::steady_clock::now();
    w.advance(static_cast<std::uint64_t>(steps));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double ps = static_cast<double>(n) * static_cast<double>(steps);
    std::printf("| %lld | %lld | %d | %.3f | %.1f | %.3e | %.2f | %llu | %.0f |\n", n, steps,
                w.threads(), s, 1e9 * s / ps, ps / s,
                static_cast<double>(w.pair_list().entries()) / static_cast<double>(n),
                static_cast<unsigned long long>(w.rebuild_count()), static_cast<double>(ru.ru_maxrss) / 1024.0);
    std::fflush(stdout);
  }
  return 0;
}
