# driver: the time loops of a run (DEM now; the coupled macro-step loop next). It owns when
# rows, snapshots and checkpoints are written, the stop requests and the fault path; io/ only
# reads and writes the files. Depends on dem and io; dem, kinetics and io never include it
# (tests/module_boundaries.cmake).
add_library(thixodem_driver
  dem_run_session.cpp      # DemRunSession: outputs, checkpoints, stop and fault for a loop that steps in chunks
  dem_run.cpp              # run_dem / run_dem_with_checkpoints (thixodem dem), resume_dem_run
)
target_include_directories(thixodem_driver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_driver PUBLIC thixodem_io thixodem_dem PRIVATE thixodem_warnings)
