# Helpers of the benchmarks and tests, not part of the engine library: the standard benchmark
# scene as code, and bonding every touching pair (the bonded bench).
add_library(thixodem_bench_support STATIC standard_scene.cpp bonding.cpp)
target_link_libraries(thixodem_bench_support PUBLIC thixodem_dem PRIVATE thixodem_warnings)
