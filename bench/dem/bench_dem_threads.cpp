// bench_dem_threads: the 1 → N thread speed-up of the standard scene (bench/support/standard_scene.hpp),
// measured so that a shared, noisy machine still gives a fair ratio: several worlds in one
// process, advanced in turn in blocks of the same steps (the worlds follow the same trajectory
// to rounding, so block k costs the same work in each), each block timed on its own. The ratio
// of the per-block minima over --rounds repetitions of the whole sequence is the speed-up of a
// quiet machine; the ratio of the sums is that of this run.
//
//   bench_dem_threads [--threads N] [--steps S] [--block B] [--rounds R] [--rotor]
//                     [--pin auto|on|off] [--balance cost|measured|both]
//
// The worlds: one thread on thread 0's CPU (the reference of the speed-up), N threads with the
// chosen balance of their ranges (both: one world each, cost and measured), and — when the N
// threads are bound to CPUs — one thread on each of the other N − 1 CPUs: the virtual CPUs of a
// shared host are often not equally fast (on the benchmark machine one ran 1.4× slower than
// the other for minutes), and then N threads can at best reach Σ_c speed_c / speed_0, the
// machine's "capacity". Also (when bound) one more one-thread world per CPU, advanced all at
// the same time, each on its CPU: the capacity while every CPU is busy ("busy": a guest's CPUs
// share caches, memory and the host's other cores, so two busy CPUs may each run slower than
// one alone, and N threads cannot beat that). Prints one table row per block and, for the
// fall (the first 4000 steps) and the settled bed, each N-thread world's speed-up and its
// efficiency against both capacities.
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench/support/standard_scene.hpp"
#include "dem/thread_affinity.hpp"

using namespace thixodem::dem;
using namespace thixodem::bench;

namespace {

struct Runner {
  std::string name;
  std::unique_ptr<World> world;
  int cpu = -1;  // one-thread worlds on another CPU: the calling thread moves there for its blocks
  bool concurrent = false;  // one of the worlds advanced together, one per CPU
  std::vector<double> best, sum;
};

bool bind_calling_thread(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, rounds = 1;
  long long steps = 20000, block = 1000;
  StandardScene s;
  ThreadPinning pin = ThreadPinning::automatic;
  std::string balance = "measured";
  const char* usage =
      "usage: bench_dem_threads [--threads N] [--steps S] [--block B] [--rounds R] [--rotor] "
      "[--pin auto|on|off] [--balance cost|measured|both]\n";
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const char* v = a + 1 < argc ? argv[a + 1] : nullptr;
    if (arg == "--rotor") {
      s.rotor = true;
      continue;
    }
    if (!v) {
      std::fputs(usage, stderr);
      return 2;
    }
    ++a;
    if (arg == "--threads") threads = std::atoi(v);
    else if (arg == "--steps") steps = std::atoll(v);
    else if (arg == "--block") block = std::atoll(v);
    else if (arg == "--rounds") rounds = std::atoi(v);
    else if (arg == "--pin") pin = parse_thread_pinning(v);
    else if (arg == "--balance" && (std::string(v) == "both" || std::string(v) == "cost" ||
                                    std::string(v) == "measured"))
      balance = v;
    else {
      std::fprintf(stderr, "unknown option or value: %s %s\n%s", arg.c_str(), v, usage);
      return 2;
    }
  }
  const PinningReport pinning = pin_openmp_threads(threads, pin);
  std::printf("%s\n", pinning.detail.c_str());
  std::vector<RangeBalance> balances;
  if (balance != "measured") balances.push_back(RangeBalance::cost);
  if (balance != "cost") balances.push_back(RangeBalance::measured);
  const auto n_blocks = static_cast<std::size_t>((steps + block - 1) / block);
  using clock = std::chrono::steady_clock;
  std::vector<Runner> runners;
  for (int r = 0; r < rounds; ++r) {
    // the worlds of this round (set up afresh: every round starts from the loose packing)
    std::vector<Runner> round;
    auto add = [&](std::string name, WorldConfig c, int cpu) {
      Runner q;
      q.name = std::move(name);
      q.world = std::make_unique<World>(c, s.contact, s.contact);
      q.cpu = cpu;
      populate_standard_world(*q.world, s);
      q.world->initialize();
      round.push_back(std::move(q));
    };
    add("1 thread, CPU " + (pinning.pinned ? std::to_string(pinning.cpus[0]) : std::string("any")),
        standard_config(s, 1), -1);
    for (const RangeBalance b : balances) {
      WorldConfig c = standard_config(s, threads);
      c.balance = b;
      add(std::to_string(threads) + " threads, " + to_string(b), c, -1);
    }
    if (pinning.pinned) {
      for (std::size_t t = 1; t < pinning.cpus.size(); ++t)
        add("1 thread, CPU " + std::to_string(pinning.cpus[t]), standard_config(s, 1),
            pinning.cpus[t]);
      for (std::size_t t = 0; t < pinning.cpus.size(); ++t) {
        add("1 thread, CPU " + std::to_string(pinning.cpus[t]) + ", all busy", standard_config(s, 1),
            pinning.cpus[t]);
        round.back().concurrent = true;
      }
    }
    if (runners.empty())
      for (const Runner& q : round) {
        Runner keep;
        keep.name = q.name;
        keep.cpu = q.cpu;
        keep.concurrent = q.concurrent;
        keep.best.assign(n_blocks, std::numeric_limits<double>::infinity());
        keep.sum.assign(n_blocks, 0.0);
        runners.push_back(std::move(keep));
      }
    long long done = 0;
    for (std::size_t b = 0; b < n_blocks; ++b) {
      const auto k = static_cast<std::uint64_t>(std::min(block, steps - done));
      // rotate which world goes first, so a slow spell does not always hit the same one
      bool together_done = false;
      for (std::size_t q0 = 0; q0 < round.size(); ++q0) {
        const std::size_t q = (q0 + b) % round.size();
        Runner& run = round[q];
        if (run.concurrent) {  // the first one in this rotation advances them all, each on its CPU
          if (together_done) continue;
          together_done = true;
          std::vector<double> took(round.size(), 0.0);
          std::vector<std::thread> team;
          for (std::size_t c = 0; c < round.size(); ++c)
            if (round[c].concurrent)
              team.emplace_back([&, c] {
                bind_calling_thread(round[c].cpu);
                const auto t0 = clock::now();
                round[c].world->advance(k);
                took[c] = std::chrono::duration<double>(clock::now() - t0).count();
              });
          for (std::thread& th : team) th.join();
          for (std::size_t c = 0; c < round.size(); ++c)
            if (round[c].concurrent) {
              runners[c].best[b] = std::min(runners[c].best[b], took[c]);
              runners[c].sum[b] += took[c];
            }
          continue;
        }
        if (run.cpu >= 0) bind_calling_thread(run.cpu);
        const auto t0 = clock::now();
        run.world->advance(k);
        const double t = std::chrono::duration<double>(clock::now() - t0).count();
        if (run.cpu >= 0) bind_calling_thread(pinning.cpus[0]);
        runners[q].best[b] = std::min(runners[q].best[b], t);
        runners[q].sum[b] += t;
      }
      done += static_cast<long long>(k);
    }
    for (const Runner& q : round) {
      const PhaseTimes& pt = q.world->phase_times();
      std::printf("round %d, %-22s stepping %.3f s = integrate %.3f + neighbor %.3f + contact %.3f + other %.3f",
                  r + 1, (q.name + ":").c_str(), pt.stepping_s, pt.integrate_s, pt.neighbor_s,
                  pt.contact_s, pt.other_s());
      if (q.world->threads() > 1) {
        std::printf("; %llu rebalances, shares", static_cast<unsigned long long>(q.world->rebalance_count()));
        for (const double share : q.world->range_shares()) std::printf(" %.3f", share);
      }
      std::printf("\n");
    }
  }
  std::printf("block_end_step");
  for (const Runner& q : runners) std::printf("  %s [s]", q.name.c_str());
  std::printf("   (minima over rounds)\n");
  long long done = 0;
  const std::size_t n_multi = balances.size();
  std::vector<double> fall(runners.size(), 0.0), settled(runners.size(), 0.0), all_sums(runners.size(), 0.0);
  for (std::size_t b = 0; b < n_blocks; ++b) {
    done = std::min(steps, done + block);
    std::printf("%14lld", done);
    for (std::size_t q = 0; q < runners.size(); ++q) {
      std::printf("  %8.4f", runners[q].best[b]);
      (done <= 4000 ? fall : settled)[q] += runners[q].best[b];
      all_sums[q] += runners[q].sum[b];
    }
    std::printf("\n");
  }
  // capacity: N one-thread worlds, one per CPU, would do Σ_c 1/t_c of the work per second
  // and while all are busy: Σ_c 1/t_c of the worlds advanced together
  auto report = [&](const char* what, const std::vector<double>& t) {
    if (!(t[0] > 0.0)) return;
    double capacity = 1.0, busy = 0.0;  // in units of CPU 0's speed
    for (std::size_t q = 1 + n_multi; q < runners.size(); ++q)
      (runners[q].concurrent ? busy : capacity) += t[0] / t[q];
    const bool with_capacity = runners.size() > 1 + n_multi;
    std::printf("%-20s", what);
    for (std::size_t m = 1; m <= n_multi; ++m) {
      const double speedup = t[0] / t[m];
      std::printf("  %s: %.3fx", runners[m].name.c_str(), speedup);
      if (with_capacity)
        std::printf(" = %.0f %% of capacity, %.0f %% of busy", 100.0 * speedup / capacity,
                    100.0 * speedup / busy);
    }
    if (with_capacity)
      std::printf("; capacity %.3fx (each CPU's one-thread speed alone), busy %.3fx (all CPUs at once)",
                  capacity, busy);
    std::printf("\n");
  };
  report("fall (to step 4000):", fall);
  report("settled bed:", settled);
  std::vector<double> whole(runners.size());
  for (std::size_t q = 0; q < runners.size(); ++q) whole[q] = fall[q] + settled[q];
  report("whole run (minima):", whole);
  report("whole run (sums):", all_sums);
  return 0;
}
