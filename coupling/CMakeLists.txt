# coupling: the macro step between the kinetics and the DEM — counts to DEM targets (Eqs 14–17),
# the topology that realises them (bonds, clumps), and the shear rate measured back from the
# DEM. The only module that sees both engines.
add_library(thixodem_coupling
  dem_targets.cpp
  strain_rate.cpp
  topology_planner.cpp
)
target_include_directories(thixodem_coupling PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_coupling PUBLIC thixodem_kinetics thixodem_dem PRIVATE thixodem_warnings)
