# driver: the time loops of a run. It owns when rows, snapshots and checkpoints are written, the
# stop requests and the fault path; io/ only reads and writes the files. The DEM run of
# `thixodem dem`, and the coupled macro-step loop of `thixodem run` with its lab tests (the
# B-type viscometer, the flow table) and what they read from a run (steady torques, loop areas). Depends on
# coupling (so on dem and kinetics) and io; dem, kinetics and io never include it
# (tests/module_boundaries.cmake).
add_library(thixodem_driver
  dem_run_session.cpp      # DemRunSession: outputs, checkpoints, stop and fault for a loop that steps in chunks
  dem_run.cpp              # run_dem / run_dem_with_checkpoints (thixodem dem), resume_dem_run
  settle.cpp               # settling a filled sample until it is at rest
  settle_cache.cpp         # the settled sample cached on disk, keyed by its inputs
  coupled_sample.cpp       # the macro step: DEM, shear rate, kinetics, reclassification, stiffness
  sample_assembly.cpp      # what every coupled test's sample has: bond law, bonds, clumps, the coupled sample
  viscometer_analysis.cpp  # protocol, steady torque, loop areas
  viscometer_sample.cpp    # the viscometer's sample as a DEM world, assembled with bonds and clumps
  viscometer_run.cpp       # the viscometer test as resumable work units
  viscometer_report.cpp    # summary.json, the torque table
  coupled_section.cpp      # the checkpoint and summary fields every coupled test shares (sample state, settling)
  coupled_run.cpp          # thixodem run: the units through a DEM run session (outputs, checkpoints, restart)
  evaluation.cpp           # evaluators (scene text -> observables), run as batches over an ensemble pool
  evaluation_cache.cpp     # one file per finished evaluation, keyed by its scene text
  evaluators.cpp           # the built-in evaluators (kinetics)
  calibration.cpp          # thixodem calibrate: NLopt over batches of evaluations
  flowtable_analysis.cpp   # the flow table's spread as a ruler measures it
  flowtable_sample.cpp     # the flow table's sample: cone with its filling collar, table, fill
  flowtable_run.cpp        # the flow-table test: fresh samples, rest, lift, drops, spread; outputs, restart
)
target_include_directories(thixodem_driver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_driver PUBLIC thixodem_coupling thixodem_io thixodem_dem thixodem_ensemble
                      PRIVATE NLopt::nlopt thixodem_warnings)

# The ensemble pool (driver/ensemble.hpp): MPI ranks or this process. MPI is linked into this
# library only, and only its ensemble_mpi.cpp includes mpi.h; the HDF5 of every other target
# stays the serial one.
add_library(thixodem_ensemble ensemble.cpp)
target_include_directories(thixodem_ensemble PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_ensemble PRIVATE thixodem_warnings)
if(THIXODEM_WITH_MPI)
  target_sources(thixodem_ensemble PRIVATE ensemble_mpi.cpp)
  target_compile_definitions(thixodem_ensemble PRIVATE THIXODEM_WITH_MPI=1)
  target_link_libraries(thixodem_ensemble PRIVATE MPI::MPI_C)
endif()
