# Parallel bonds and rigid clumps: the components (parallel_bond, clump_body) and their engine
# integration (bond_network, clump_system, the particle class). docs/BONDS_CLUMPS.md.
add_executable(test_bonds
  test_bond_law.cpp
  test_bond_rotation.cpp
  test_bond_dynamics.cpp
  test_clump_body.cpp
  test_clump_dynamics.cpp
  test_hot_path.cpp
  test_engine_bonds.cpp
  test_engine_clumps.cpp
  test_engine_checkpoint.cpp
  test_particle_class.cpp)
target_link_libraries(test_bonds PRIVATE thixodem_io thixodem_dem thixodem_bench_support
                      Catch2::Catch2WithMain thixodem_warnings)
catch_discover_tests(test_bonds TEST_PREFIX "bonds: ")
# Eigen's 12x12 eigen-solver, built for AVX-512 (THIXODEM_NATIVE), trips GCC 12's false
# -Wmaybe-uninitialized / -Wuninitialized on _mm256_undefined_pd (GCC PR 105593, fixed in GCC 13).
set_source_files_properties(test_bond_dynamics.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-uninitialized")

# Micro-benchmark of the per-step bond law (not a test; build with --target bench_bond_step).
add_executable(bench_bond_step EXCLUDE_FROM_ALL bench_bond_step.cpp)
target_link_libraries(bench_bond_step PRIVATE thixodem_dem thixodem_warnings)

# Bonded / unbonded speed of the standard bench scene (not a test; --target bench_bonded_scene).
add_executable(bench_bonded_scene EXCLUDE_FROM_ALL bench_bonded_scene.cpp)
target_link_libraries(bench_bonded_scene PRIVATE thixodem_bench_support thixodem_warnings)
