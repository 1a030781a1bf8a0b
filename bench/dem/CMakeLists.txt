# DEM engine benchmarks. Executables only, never ctest tests:
#   bench_dem          the standard scene (bench/peers/run_peers.sh runs it beside LAMMPS/LIGGGHTS)
#   bench_dem_scaling  cost per particle-step from 1e3 to 1e6 particles (the O(N) table)
#   bench_dem_threads  the 1 → N thread speed-up, both thread counts interleaved in one process
add_executable(bench_dem bench_dem.cpp)
target_link_libraries(bench_dem PRIVATE thixodem_bench_support thixodem_warnings)
add_executable(bench_dem_scaling bench_dem_scaling.cpp)
target_link_libraries(bench_dem_scaling PRIVATE thixodem_dem thixodem_warnings)
add_executable(bench_dem_threads bench_dem_threads.cpp)
target_link_libraries(bench_dem_threads PRIVATE thixodem_bench_support thixodem_warnings)
