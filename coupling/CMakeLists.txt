# coupling: kinetics → DEM at each macro step (class counts, bond stiffness, reclassification)
# and, later, the shear rate measured back from the DEM. The only module that sees both engines.
add_library(thixodem_coupling
  dem_targets.cpp
)
target_include_directories(thixodem_coupling PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_coupling PUBLIC thixodem_kinetics thixodem_dem PRIVATE thixodem_warnings)
