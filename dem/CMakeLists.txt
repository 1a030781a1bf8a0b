# Placeholder until the DEM engine lands (issue 3).
add_library(thixodem_dem INTERFACE)
target_include_directories(thixodem_dem INTERFACE ${PROJECT_SOURCE_DIR})
