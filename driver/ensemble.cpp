#include "driver/ensemble.hpp"

#include <cstdlib>

#include "driver/ensemble_mpi.hpp"

namespace thixodem::driver {
namespace {

class SerialPool final : public EnsemblePool {
 public:
  explicit SerialPool(EnsembleJobFunction job) : job_(std::move(job)) {}
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<std::string> run(const std::vector<std::string>& jobs) override {
    std::vector<std::string> out;
    out.reserve(jobs.size());
    for (const auto& j : jobs) out.push_back(job_(j));
    return out;
  }
  void serve() override {}
  std::string describe() const override { return "serial (one process)"; }

 private:
  EnsembleJobFunction job_;
};

}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (const char* s = std::getenv(v); s && *s) return true;
  return false;
}

std::unique_ptr<EnsemblePool> make_serial_pool(EnsembleJobFunction job) {
  return std::make_unique<SerialPool>(std::move(job));
}

std::unique_ptr<EnsemblePool> make_ensemble_pool(EnsembleJobFunction job) {
  if (ensemble_built_with_mpi() && launched_by_mpi()) return make_mpi_pool(std::move(job));
  return make_serial_pool(std::move(job));
}

#ifndef THIXODEM_WITH_MPI
bool ensemble_built_with_mpi() { return false; }
std::unique_ptr<EnsemblePool> make_mpi_pool(EnsembleJobFunction job) { return make_serial_pool(std::move(job)); }
#endif

}  // namespace thixodem::driver
