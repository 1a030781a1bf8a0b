# Benchmarks: separate executables/commands, never ctest tests.
add_subdirectory(support)  # the standard scene and bonding helpers (benchmarks, tests)
add_subdirectory(dem)      # DEM engine benchmarks (bench/dem/CMakeLists.txt)
