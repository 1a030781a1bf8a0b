# DEM scene format and DEM outputs: the scene reader's bad-input classes
# (each an InputError naming file, line, key), the HDF5 + XDMF + CSV writer (readable, XDMF
# pointing at existing datasets of the right size, atomic, the NaN fault keeping the last good
# snapshot), and end-to-end runs of `thixodem dem` and `thixodem bench dem --json`.
add_executable(test_dem_io
  test_scene_dem.cpp
  test_dem_output.cpp
  test_dem_cli.cpp
  test_world_checkpoint.cpp
  test_dem_restart.cpp
  test_dem_append.cpp
)
target_link_libraries(test_dem_io PRIVATE thixodem_driver thixodem_io thixodem_dem thixodem_bench_support Catch2::Catch2WithMain
                                          thixodem_warnings)
target_compile_definitions(test_dem_io PRIVATE
  THIXODEM_EXE="$<TARGET_FILE:thixodem>"
  THIXODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_dem_io thixodem)  # the end-to-end cases run the executable
# Threads that wait passively: the two-thread cases (restart bit-identity on 2 threads) take
# ~0.05 s on an idle machine but seconds when the cores are shared and OpenMP spins at its
# barriers. The wait policy changes no result (the sums run in the same order).
catch_discover_tests(test_dem_io TEST_PREFIX "dem_io: "
                     PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
