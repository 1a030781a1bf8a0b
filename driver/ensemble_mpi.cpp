// The MPI pool: the only file of thixodem that includes mpi.h (MPI's C API; the C++ bindings
// left the standard with MPI-3).
//
// Protocol, per batch: the root broadcasts a command word (1 = a batch, 0 = stop), then the
// batch (its length, the concatenated jobs and their lengths); every rank runs the jobs i with
// i mod K == rank in order; the other ranks send each result to the root with tag i (its
// length, then the text) and the root receives them in job order after running its own share.
// Only the thread that initialised MPI calls it (MPI_THREAD_FUNNELED), so the jobs may use
// OpenMP freely. A rank that waits (the root for a result, the others for the next batch)
// polls its request every millisecond and sleeps in between instead of blocking in MPI: Open
// MPI's blocking calls spin on a core, which would take that core from the OpenMP threads of
// the ranks still running (a job lasts seconds to minutes, so a millisecond costs nothing).
// mpi.h of Open MPI (and MPICH) pulls in the deprecated C++ bindings when compiled as C++,
// which would need libmpi_cxx; the C API is all this file uses.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <thread>
#include <stdexcept>

#include "driver/ensemble_mpi.hpp"

namespace thixodem::driver {
namespace {

constexpr int command_batch = 1;
constexpr int command_stop = 0;

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

void wait_sleeping(MPI_Request& request) {
  for (;;) {
    int done = 0;
    check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test");
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

class MpiPool final : public EnsemblePool {
 public:
  explicit MpiPool(EnsembleJobFunction job) : job_(std::move(job)) {
    int provided = 0;
    check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiPool() override {
    if (rank_ == 0) {
      try {
        send_command(command_stop);
      } catch (...) {
      }
    }
    MPI_Finalize();
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::string describe() const override { return "MPI, " + std::to_string(size_) + " ranks"; }

  std::vector<std::string> run(const std::vector<std::string>& jobs) override {
    if (rank_ != 0) throw std::logic_error("EnsemblePool::run is the root's");
    send_command(command_batch);
    broadcast_batch(jobs);
    std::vector<std::string> out(jobs.size());
    for (std::size_t i = 0; i < jobs.size(); ++i)
      if (rank_of_job(i) == 0) out[i] = run_job(jobs[i]);
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const int from = rank_of_job(i);
      if (from == 0) continue;
      const int tag = static_cast<int>(i);
      long long n = 0;
      MPI_Request request;
      check(MPI_Irecv(&n, 1, MPI_LONG_LONG, from, tag, MPI_COMM_WORLD, &request), "MPI_Irecv");
      wait_sleeping(request);
      out[i].resize(static_cast<std::size_t>(n));
      check(MPI_Recv(out[i].data(), static_cast<int>(n), MPI_CHAR, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
            "MPI_Recv");
    }
    return out;
  }

  void serve() override {
    if (rank_ == 0) return;
    for (;;) {
      int cmd = command_stop;
      MPI_Request request;
      check(MPI_Ibcast(&cmd, 1, MPI_INT, 0, MPI_COMM_WORLD, &request), "MPI_Ibcast");
      wait_sleeping(request);
      if (cmd == command_stop) return;
      const std::vector<std::string> jobs = receive_batch();
      for (std::size_t i = 0; i < jobs.size(); ++i) {
        if (rank_of_job(i) != rank_) continue;
        std::string r = run_job(jobs[i]);
        long long n = static_cast<long long>(r.size());
        const int tag = static_cast<int>(i);
        check(MPI_Send(&n, 1, MPI_LONG_LONG, 0, tag, MPI_COMM_WORLD), "MPI_Send");
        check(MPI_Send(r.data(), static_cast<int>(n), MPI_CHAR, 0, tag, MPI_COMM_WORLD), "MPI_Send");
      }
    }
  }

 private:
  // The command word: a non-blocking broadcast on every rank (a blocking and a non-blocking
  // collective do not match in MPI).
  static void send_command(int cmd) {
    MPI_Request request;
    check(MPI_Ibcast(&cmd, 1, MPI_INT, 0, MPI_COMM_WORLD, &request), "MPI_Ibcast");
    wait_sleeping(request);
  }

  std::string run_job(const std::string& job) {
    try {
      return job_(job);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "thixodem: rank %d: a job failed: %s\n", rank_, e.what());
    } catch (...) {
      std::fprintf(stderr, "thixodem: rank %d: a job failed\n", rank_);
    }
    MPI_Abort(MPI_COMM_WORLD, 1);
    return {};
  }

  void broadcast_batch(const std::vector<std::string>& jobs) {
    std::vector<long long> lengths;
    std::string all;
    for (const auto& j : jobs) {
      lengths.push_back(static_cast<long long>(j.size()));
      all += j;
    }
    long long count = static_cast<long long>(jobs.size()), total = static_cast<long long>(all.size());
    check(MPI_Bcast(&count, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
    check(MPI_Bcast(&total, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
    check(MPI_Bcast(lengths.data(), static_cast<int>(count), MPI_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
    check(MPI_Bcast(all.data(), static_cast<int>(total), MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
  }

  std::vector<std::string> receive_batch() {
    long long count = 0, total = 0;
    check(MPI_Bcast(&count, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
    check(MPI_Bcast(&total, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
    std::vector<long long> lengths(static_cast<std::size_t>(count));
    std::string all(static_cast<std::size_t>(total), '\0');
    check(MPI_Bcast(lengths.data(), static_cast<int>(count), MPI_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
    check(MPI_Bcast(all.data(), static_cast<int>(total), MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
    std::vector<std::string> jobs;
    std::size_t at = 0;
    for (long long n : lengths) {
      jobs.push_back(all.substr(at, static_cast<std::size_t>(n)));
      at += static_cast<std::size_t>(n);
    }
    return jobs;
  }

  EnsembleJobFunction job_;
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace

bool ensemble_built_with_mpi() { return true; }

std::unique_ptr<EnsemblePool> make_mpi_pool(EnsembleJobFunction job) {
  return std::make_unique<MpiPool>(std::move(job));
}

}  // namespace thixodem::driver
