#pragma once
// A pool of processes that runs a batch of independent jobs: the ranks of an MPI job when the
// command was launched by mpirun (and thixodem was built with MPI), else this process alone.
// Jobs and results are text (the evaluation layer sends JSON, driver/evaluation.hpp), so the
// MPI code (driver/ensemble_mpi.cpp, the only file that includes mpi.h) knows nothing of what
// it carries.
//
// SPMD: every rank runs the same command. Rank 0 (the root) reads the inputs, decides the
// batches, prints and writes every output; it calls run(). Every other rank calls serve(),
// which runs its share of each batch the root sends and returns when the root's pool is
// destroyed. Job i of a batch runs on rank i mod K (static, round robin: the root works too),
// and run() returns the results in job order, so what the root computes from them does not
// depend on K. A job function must not throw: the pool cannot bring an exception of another
// rank back, so it prints one that escapes and aborts the MPI job (MPI_Abort).
//
// A rank that dies (killed, out of memory) makes mpirun end the whole job; what survives is
// what the job function stored before (the calibration's evaluation cache: a rerun repeats
// only the unfinished evaluations).
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace thixodem::driver {

using EnsembleJobFunction = std::function<std::string(const std::string& job)>;

class EnsemblePool {
 public:
  virtual ~EnsemblePool() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  bool is_root() const { return rank() == 0; }
  // Root only: runs every job (job i on rank i mod size()) and returns their results in job order.
  virtual std::vector<std::string> run(const std::vector<std::string>& jobs) = 0;
  // The rank that runs job i of a batch.
  int rank_of_job(std::size_t i) const { return static_cast<int>(i % static_cast<std::size_t>(size())); }
  // Ranks other than the root: run the root's batches until it closes the pool.
  virtual void serve() = 0;
  // "serial" or "MPI, K ranks".
  virtual std::string describe() const = 0;
};

// The pool of this process: MPI when built with it and launched by mpirun (Open MPI's
// OMPI_COMM_WORLD_SIZE, or PMI_SIZE / PMIX_RANK of other launchers, in the environment), else
// serial. Call it before any OpenMP region (MPI is initialised with MPI_THREAD_FUNNELED: only
// this thread talks to MPI). At most one pool per process.
std::unique_ptr<EnsemblePool> make_ensemble_pool(EnsembleJobFunction job);
// The pool that runs every job here, in order.
std::unique_ptr<EnsemblePool> make_serial_pool(EnsembleJobFunction job);

// Whether this binary was built with MPI, and whether this process was launched by an MPI
// launcher (then make_ensemble_pool gives an MPI pool).
bool ensemble_built_with_mpi();
bool launched_by_mpi();

}  // namespace thixodem::driver
