# One Catch2 executable per module; every TEST_CASE is a ctest test (catch_discover_tests runs
# each binary once at build time to list them). Catch2WithMain provides main().
add_subdirectory(io)
add_subdirectory(kinetics)
add_subdirectory(dem)
add_subdirectory(bonds)
add_subdirectory(cli)
add_subdirectory(coupling)
add_subdirectory(dem_physics)
add_subdirectory(dem_io)

# Module boundaries: kinetics and dem never include each other; only coupling sees both.
add_test(NAME "module boundaries: kinetics and dem are independent"
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/module_boundaries.cmake)
