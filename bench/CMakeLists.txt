# Benchmarks: separate executables/commands, never ctest tests.
add_subdirectory(dem)  # D: DEM engine benchmarks (bench/dem/CMakeLists.txt)
