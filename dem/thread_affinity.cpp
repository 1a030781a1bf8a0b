// Binding OpenMP threads to CPUs (see thread_affinity.hpp for why and when).
#include "dem/thread_affinity.hpp"

#include <omp.h>
#include <pthread.h>
#include <sched.h>

#include <cstdlib>
#include <stdexcept>

namespace thixodem::dem {
namespace {

std::vector<int> cpus_of(const cpu_set_t& set) {
  std::vector<int> out;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) out.push_back(c);
  return out;
}

// The mask of the first call: after binding, the calling thread's own mask is one CPU.
const std::vector<int>& initial_cpus() {
  static const std::vector<int> cpus = [] {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) != 0) return std::vector<int>{};
    return cpus_of(set);
  }();
  return cpus;
}

std::string list(const std::vector<int>& v) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? "," : "") + std::to_string(v[k]);
  return s;
}

const char* runtime_binding_variable() {
  for (const char* name : {"OMP_PROC_BIND", "OMP_PLACES", "GOMP_CPU_AFFINITY"})
    if (const char* v = std::getenv(name); v && *v) return name;
  return nullptr;
}

}  // namespace

ThreadPinning parse_thread_pinning(std::string_view word) {
  if (word == "auto") return ThreadPinning::automatic;
  if (word == "on") return ThreadPinning::on;
  if (word == "off") return ThreadPinning::off;
  throw std::invalid_argument("thread pinning: expected auto, on or off, got '" +
                              std::string(word) + "'");
}

const char* to_string(ThreadPinning mode) {
  switch (mode) {
    case ThreadPinning::automatic: return "auto";
    case ThreadPinning::on: return "on";
    case ThreadPinning::off: return "off";
  }
  return "?";
}

std::vector<int> usable_cpus() { return initial_cpus(); }

PinningReport pin_openmp_threads(int threads, ThreadPinning mode) {
  PinningReport rep;
  const std::vector<int>& cpus = initial_cpus();
  const auto n_cpus = static_cast<int>(cpus.size());
  if (mode == ThreadPinning::off) {
    rep.detail = "threads not bound (--pin-threads off)";
    return rep;
  }
  if (const char* var = runtime_binding_variable()) {
    rep.detail = std::string("threads left to the OpenMP runtime's binding (") + var + " is set)";
    return rep;
  }
  if (threads <= 1) {
    rep.detail = "one thread: not bound";
    return rep;
  }
  if (n_cpus < threads) {
    rep.detail = std::to_string(threads) + " threads on " + std::to_string(n_cpus) +
                 " usable CPUs: not bound";
    return rep;
  }
  if (mode == ThreadPinning::automatic && n_cpus != threads) {
    rep.detail = std::to_string(threads) + " threads on " + std::to_string(n_cpus) +
                 " usable CPUs: not bound (auto binds only a run that fills its CPUs; "
                 "--pin-threads on binds anyway)";
    return rep;
  }
  std::vector<int> failed(static_cast<std::size_t>(threads), 0);
  std::vector<int> team(static_cast<std::size_t>(threads), -1);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const auto k = static_cast<std::size_t>(t);
    team[k] = omp_get_num_threads();
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpus[k], &set);
    failed[k] = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  }
  if (team[0] != threads) {
    rep.detail = "the OpenMP runtime gave " + std::to_string(team[0]) + " threads instead of " +
                 std::to_string(threads) + ": not bound";
    return rep;
  }
  for (int t = 0; t < threads; ++t)
    if (failed[static_cast<std::size_t>(t)] != 0) {
      rep.detail = "binding thread " + std::to_string(t) + " to CPU " +
                   std::to_string(cpus[static_cast<std::size_t>(t)]) + " failed: not bound";
      return rep;
    }
  rep.pinned = true;
  rep.cpus.assign(cpus.begin(), cpus.begin() + threads);
  rep.detail = "threads 0.." + std::to_string(threads - 1) + " bound to CPUs " + list(rep.cpus);
  return rep;
}

}  // namespace thixodem::dem
