# Physics test suite of the DEM engine (its tests and hard cases): every expected value
# comes from an analytic solution (derived in the header comment of each file and in
# physics_support.hpp), never from the engine itself. Each TEST_CASE is one ctest test,
# "dem: <case>".
add_executable(test_dem_physics
  test_impact.cpp
  test_friction.cpp
  test_conservation.cpp
  test_rotating_walls.cpp
  test_time_step.cpp
  test_hard_cases.cpp
  test_bad_input.cpp)
target_link_libraries(test_dem_physics PRIVATE thixodem_dem Catch2::Catch2WithMain thixodem_warnings)
# OMP_WAIT_POLICY=PASSIVE: the 2-thread cases run several parallel regions per step; with the
# default (spinning) policy on a loaded 2-core machine a waiting thread burns the core its
# partner needs, and a 0.2 s case takes 5 s. It changes scheduling only, never results.
catch_discover_tests(test_dem_physics TEST_PREFIX "dem physics: "
                     PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
