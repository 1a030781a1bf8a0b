// Binding OpenMP threads to CPUs (dem/thread_affinity.hpp): what is bound, when, and that the
// binding holds for later parallel regions of the same size.
#include <omp.h>
#include <pthread.h>
#include <sched.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <vector>

#include "dem/thread_affinity.hpp"

using namespace thixodem::dem;

namespace {

// The CPU set of each thread of a team of n, as seen from inside a parallel region.
std::vector<std::vector<int>> team_masks(int n) {
  std::vector<std::vector<int>> out(static_cast<std::size_t>(n));
#pragma omp parallel num_threads(n)
  {
    cpu_set_t set;
    CPU_ZERO(&set);
    pthread_getaffinity_np(pthread_self(), sizeof set, &set);
    auto& mine = out[static_cast<std::size_t>(omp_get_thread_num())];
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set)) mine.push_back(c);
  }
  return out;
}

// Gives every thread of a team of n the process's original mask back (the test binary may run
// more cases after this one in the same process).
struct RestoreMasks {
  int n;
  ~RestoreMasks() {
    const std::vector<int> cpus = usable_cpus();
#pragma omp parallel num_threads(n)
    {
      cpu_set_t set;
      CPU_ZERO(&set);
      for (int c : cpus) CPU_SET(c, &set);
      pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    }
  }
};

// No binding variable of the OpenMP runtime is set during a case (restored afterwards).
struct NoRuntimeBinding {
  std::vector<std::pair<const char*, std::string>> saved;
  NoRuntimeBinding() {
    for (const char* name : {"OMP_PROC_BIND", "OMP_PLACES", "GOMP_CPU_AFFINITY"}) {
      if (const char* v = std::getenv(name)) saved.emplace_back(name, v);
      unsetenv(name);
    }
  }
  ~NoRuntimeBinding() {
    for (const auto& [name, value] : saved) setenv(name, value.c_str(), 1);
  }
};

}  // namespace

TEST_CASE("thread pinning words auto on off are parsed and anything else is refused naming them") {
  CHECK(parse_thread_pinning("auto") == ThreadPinning::automatic);
  CHECK(parse_thread_pinning("on") == ThreadPinning::on);
  CHECK(parse_thread_pinning("off") == ThreadPinning::off);
  CHECK(std::string(to_string(ThreadPinning::automatic)) == "auto");
  try {
    parse_thread_pinning("yes");
    FAIL("accepted 'yes'");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("auto, on or off") != std::string::npos);
  }
}

TEST_CASE("pinning on binds thread t to the t-th usable CPU and the binding holds for later regions") {
  const NoRuntimeBinding env;
  const std::vector<int> cpus = usable_cpus();
  if (cpus.size() < 2) {
    WARN("fewer than 2 usable CPUs: nothing to bind");
    return;
  }
  const RestoreMasks restore{2};
  const PinningReport rep = pin_openmp_threads(2, ThreadPinning::on);
  INFO(rep.detail);
  REQUIRE(rep.pinned);
  REQUIRE(rep.cpus == std::vector<int>{cpus[0], cpus[1]});
  for (int round = 0; round < 3; ++round) {  // libgomp reuses the pool threads in this order
    const auto masks = team_masks(2);
    CHECK(masks[0] == std::vector<int>{cpus[0]});
    CHECK(masks[1] == std::vector<int>{cpus[1]});
  }
  CHECK(rep.detail.find("bound to CPUs") != std::string::npos);
}

TEST_CASE("pinning leaves the threads alone when off or one thread or too few CPUs or a runtime binding is set") {
  const NoRuntimeBinding env;
  const std::vector<int> cpus = usable_cpus();
  const int n = static_cast<int>(cpus.size());
  const auto before = team_masks(std::max(n, 2));

  PinningReport rep = pin_openmp_threads(std::max(n, 2), ThreadPinning::off);
  CHECK_FALSE(rep.pinned);
  CHECK(rep.detail.find("off") != std::string::npos);

  rep = pin_openmp_threads(1, ThreadPinning::on);
  CHECK_FALSE(rep.pinned);
  CHECK(rep.detail.find("one thread") != std::string::npos);

  rep = pin_openmp_threads(n + 1, ThreadPinning::on);
  CHECK_FALSE(rep.pinned);
  CHECK(rep.detail.find(std::to_string(n) + " usable CPUs") != std::string::npos);

  setenv("OMP_PROC_BIND", "close", 1);
  rep = pin_openmp_threads(std::max(n, 2), ThreadPinning::on);
  unsetenv("OMP_PROC_BIND");
  CHECK_FALSE(rep.pinned);
  CHECK(rep.detail.find("OMP_PROC_BIND") != std::string::npos);

  CHECK(team_masks(std::max(n, 2)) == before);  // nothing was touched
}

TEST_CASE("pinning auto binds only a run whose threads fill the usable CPUs") {
  const NoRuntimeBinding env;
  const std::vector<int> cpus = usable_cpus();
  const int n = static_cast<int>(cpus.size());
  if (n < 2) {
    WARN("fewer than 2 usable CPUs: nothing to bind");
    return;
  }
  const RestoreMasks restore{n};
  if (n >= 3) {  // fewer threads than CPUs: another job may share them, leave the kernel to it
    const PinningReport part = pin_openmp_threads(n - 1, ThreadPinning::automatic);
    CHECK_FALSE(part.pinned);
    CHECK(part.detail.find("--pin-threads on") != std::string::npos);
  }
  const PinningReport full = pin_openmp_threads(n, ThreadPinning::automatic);
  INFO(full.detail);
  CHECK(full.pinned);
  const auto masks = team_masks(n);
  std::set<int> distinct;
  for (const auto& m : masks) {
    REQUIRE(m.size() == 1);
    distinct.insert(m[0]);
  }
  CHECK(distinct.size() == static_cast<std::size_t>(n));
}
