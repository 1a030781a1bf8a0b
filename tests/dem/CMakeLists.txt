# DEM engine tests: analytic targets, hard cases, bad input, outputs. Each case runs
# well under 2 s in a Release build.
add_executable(test_dem
  test_contact_law.cpp
  test_impacts.cpp
  test_friction.cpp
  test_conservation.cpp
  test_walls.cpp
  test_timestep.cpp
  test_hard_cases.cpp
  test_bad_input.cpp
  test_neighbors.cpp
  test_thread_affinity.cpp
  test_range_balance.cpp
  test_range_chunks.cpp
  test_bonded_law.cpp
  test_rolling_resistance.cpp
  test_hot_loop_allocations.cpp  # replaces the global operator new of this binary (counting)
)
target_link_libraries(test_dem PRIVATE thixodem_dem thixodem_bench_support Catch2::Catch2WithMain thixodem_warnings)
catch_discover_tests(test_dem TEST_PREFIX "dem: ")
