add_executable(test_coupling test_dem_targets.cpp test_strain_rate.cpp test_topology_planner.cpp)
target_link_libraries(test_coupling PRIVATE thixodem_coupling Catch2::Catch2WithMain thixodem_warnings)
catch_discover_tests(test_coupling TEST_PREFIX "coupling: ")
