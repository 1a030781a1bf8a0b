# TEMPORARY placeholder (lead).
add_library(thixodem_coupling INTERFACE)
target_link_libraries(thixodem_coupling INTERFACE thixodem_kinetics thixodem_dem)
