#pragma once
// Internal to driver/ensemble.cpp: the MPI pool (driver/ensemble_mpi.cpp, built only with
// THIXODEM_WITH_MPI; without it make_mpi_pool gives the serial pool).
#include <memory>

#include "driver/ensemble.hpp"

namespace thixodem::driver {

// Initialises MPI (MPI_THREAD_FUNNELED) and gives the pool of MPI_COMM_WORLD; the pool
// finalises MPI when destroyed (the root first tells the other ranks to stop).
std::unique_ptr<EnsemblePool> make_mpi_pool(EnsembleJobFunction job);

}  // namespace thixodem::driver
