// bench_dem_threads: the 1 → N thread speed-up of the standard scene (dem/standard_scenes.hpp),
// measured so that a shared, noisy machine still gives a fair ratio: one world per thread count
// in one process, advanced in alternating blocks of the same steps (the worlds follow the same
// trajectory to rounding, so block k costs the same work in each), each block timed on its own.
// The ratio of the per-block minima over --rounds repetitions of the whole sequence is the
// speed-up of a quiet machine; the ratio of the sums is that of this run.
//
//   bench_dem_threads [--threads N] [--steps S] [--block B] [--rounds R] [--rotor] [--pin auto|on|off] [--balance cost|measured]
//
// The N threads are bound to CPUs as `thixodem bench dem --pin-threads` does (default auto:
// when N fills the usable CPUs); the one-thread world then runs on thread 0's CPU.
// Prints one table row per block (steps, 1-thread s, N-thread s, ratio) and the totals of the
// fall (the first 4000 steps) and of the settled bed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dem/standard_scenes.hpp"
#include "dem/thread_affinity.hpp"

using namespace thixodem::dem;

int main(int argc, char** argv) {
  int threads = 2, rounds = 1;
  long long steps = 20000, block = 1000;
  StandardScene s;
  ThreadPinning pin = ThreadPinning::automatic;
  RangeBalance balance = RangeBalance::measured;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const char* v = a + 1 < argc ? argv[a + 1] : nullptr;
    if (arg == "--rotor") {
      s.rotor = true;
      continue;
    }
    if (!v) {
      std::fprintf(stderr, "usage: bench_dem_threads [--threads N] [--steps S] [--block B] [--rounds R] [--rotor] [--pin auto|on|off] [--balance cost|measured]\n");
      return 2;
    }
    ++a;
    if (arg == "--threads") threads = std::atoi(v);
    else if (arg == "--steps") steps = std::atoll(v);
    else if (arg == "--block") block = std::atoll(v);
    else if (arg == "--rounds") rounds = std::atoi(v);
    else if (arg == "--pin") pin = parse_thread_pinning(v);
    else if (arg == "--balance") balance = parse_range_balance(v);
    else {
      std::fprintf(stderr, "unknown option %s\n", arg.c_str());
      return 2;
    }
  }
  std::printf("%s\n", pin_openmp_threads(threads, pin).detail.c_str());
  const auto n_blocks = static_cast<std::size_t>((steps + block - 1) / block);
  std::vector<double> best1(n_blocks, std::numeric_limits<double>::infinity()), bestN = best1;
  std::vector<double> sum1(n_blocks, 0.0), sumN(n_blocks, 0.0);
  using clock = std::chrono::steady_clock;
  for (int r = 0; r < rounds; ++r) {
    World w1(standard_config(s, 1), s.contact, s.contact);
    WorldConfig config_N = standard_config(s, threads);
    config_N.balance = balance;
    World wN(config_N, s.contact, s.contact);
    populate_standard_world(w1, s);
    populate_standard_world(wN, s);
    w1.initialize();
    wN.initialize();
    long long done = 0;
    for (std::size_t b = 0; b < n_blocks; ++b) {
      const auto k = static_cast<std::uint64_t>(std::min(block, steps - done));
      // alternate which world goes first, so a slow spell hits both
      World* order[2] = {&w1, &wN};
      if (b % 2) std::swap(order[0], order[1]);
      double t[2];
      for (int q = 0; q < 2; ++q) {
        const auto t0 = clock::now();
        order[q]->advance(k);
        t[q] = std::chrono::duration<double>(clock::now() - t0).count();
      }
      const double t1 = b % 2 ? t[1] : t[0], tN = b % 2 ? t[0] : t[1];
      best1[b] = std::min(best1[b], t1);
      bestN[b] = std::min(bestN[b], tN);
      sum1[b] += t1;
      sumN[b] += tN;
      done += static_cast<long long>(k);
    }
    for (const World* w : {&w1, &wN}) {
      const PhaseTimes& pt = w->phase_times();
      std::printf("round %d, %d thread(s): stepping %.3f s = integrate %.3f + neighbor %.3f + contact %.3f + other %.3f\n",
                  r + 1, w->threads(), pt.stepping_s, pt.integrate_s, pt.neighbor_s, pt.contact_s,
                  pt.other_s());
    }
    std::printf("round %d, %d threads, balance %s: %llu rebalances, final shares", r + 1, threads,
                to_string(balance), static_cast<unsigned long long>(wN.rebalance_count()));
    for (const double share : wN.range_shares()) std::printf(" %.3f", share);
    std::printf("\n");
  }
  std::printf("block_end_step  t1_min_s  t%d_min_s  speedup_min  speedup_sum\n", threads);
  double f1 = 0, fN = 0, s1 = 0, sN = 0, a1 = 0, aN = 0;
  long long done = 0;
  for (std::size_t b = 0; b < n_blocks; ++b) {
    done = std::min(steps, done + block);
    std::printf("%14lld  %8.4f  %8.4f  %11.3f  %11.3f\n", done, best1[b], bestN[b], best1[b] / bestN[b],
                sum1[b] / sumN[b]);
    (done <= 4000 ? f1 : s1) += best1[b];
    (done <= 4000 ? fN : sN) += bestN[b];
    a1 += sum1[b];
    aN += sumN[b];
  }
  std::printf("fall (to step 4000): %.3f s vs %.3f s: %.3fx\n", f1, fN, fN > 0 ? f1 / fN : 0.0);
  std::printf("settled bed:         %.3f s vs %.3f s: %.3fx\n", s1, sN, sN > 0 ? s1 / sN : 0.0);
  std::printf("whole run (minima):  %.3f s vs %.3f s: %.3fx; (sums over rounds): %.3fx\n", f1 + s1,
              fN + sN, (f1 + s1) / (fN + sN), a1 / aN);
  return 0;
}
