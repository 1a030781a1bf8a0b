#pragma once
// Binding the OpenMP threads of a run to CPUs, one thread per CPU — what `OMP_PROC_BIND=true`,
// `mpirun --bind-to core` (Open MPI's default for the LAMMPS peers) and GROMACS's `-pin auto` do.
//
// Why: the engine gives each thread a fixed range of particles for every sweep of a step, so a
// particle's state and loads stay in the cache of the core that computes its contacts
// (dem/world.hpp). Unbound, the kernel moves the two threads between the two CPUs and the
// ranges' cache contents with them; binding raised the 1 → 2 thread speed-up of the standard
// scene clearly (interleaved runs, bench/RESULTS.md "Figures behind the code's design").
//
// A process-wide choice, made once by the program before its run (app/), never by the engine:
// a library that rebinds its caller's threads would surprise an embedding program. The OpenMP
// runtime's own binding wins: when OMP_PROC_BIND, OMP_PLACES or GOMP_CPU_AFFINITY is set, this
// leaves the threads alone.
#include <string>
#include <string_view>
#include <vector>

namespace thixodem::dem {

enum class ThreadPinning {
  automatic,  // bind when the run's threads fill the CPUs the process may use (GROMACS -pin auto)
  on,         // bind whenever there are at least as many usable CPUs as threads
  off,        // never bind
};

// "auto" | "on" | "off"; anything else throws std::invalid_argument naming the accepted words.
ThreadPinning parse_thread_pinning(std::string_view word);
const char* to_string(ThreadPinning mode);

struct PinningReport {
  bool pinned = false;
  std::vector<int> cpus;  // CPU of OpenMP thread t (when pinned)
  std::string detail;     // one line for the run's log: what was done, or why not
};

// Binds OpenMP threads 0..threads-1 of the calling thread's teams to the usable CPUs in order
// (thread t → the t-th CPU of the affinity mask the process started with), by running one
// parallel region of `threads` threads: libgomp keeps the same pool threads for later regions of
// that size, so the binding holds for the run. threads <= 1 or fewer usable CPUs than threads:
// nothing is bound. The mask read on the first call is kept, so a second call may re-bind.
PinningReport pin_openmp_threads(int threads, ThreadPinning mode);

// The CPUs of the affinity mask the process had at the first call of pin_openmp_threads (or now,
// if it was never called), in increasing order.
std::vector<int> usable_cpus();

}  // namespace thixodem::dem
