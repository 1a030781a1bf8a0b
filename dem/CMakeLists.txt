# thixodem_dem: the discrete-element engine (docs/DEM.md). Knows nothing of kinetics, coupling
# or io (tests/module_boundaries.cmake checks it).
add_library(thixodem_dem STATIC
  particles.cpp
  contact_params.cpp
  walls.cpp
  timestep.cpp
  neighbor_grid.cpp
  packing.cpp
  world.cpp
  world_lists.cpp
  thread_ranges.cpp        # the threads' particle ranges: cut, balance, ghost lists
  range_balance.cpp        # the measured balance rule of the thread ranges (a plain function)
  world_diagnostics.cpp
  world_checkpoint.cpp     # checkpoint / restore of the whole world state (bit-identical restart)
  contact_pass.cpp
  parallel_bond.cpp        # parallel bond law (docs/BONDS_CLUMPS.md)
  clump_body.cpp           # rigid clump body (inertia, quaternion, NO_SQUISH)
  bond_network.cpp         # the bonds as the world's BondedLaw (kernel, break queue, operations)
  thread_affinity.cpp      # binding OpenMP threads to CPUs (called by the program, not the engine)
  clump_system.cpp         # the clumps as a StepExtension (merge, member motion)
)
target_include_directories(thixodem_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_dem PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE thixodem_warnings)
# The hot loop (contact pass, integrator) is -O3, for the build host's CPU unless
# THIXODEM_NATIVE=OFF (top-level CMakeLists.txt). Eigen's
# debug assertions off in every build type: they would sit inside the per-contact loop.
# -fno-math-errno: std::sqrt becomes one instruction (no errno path); nothing here reads errno.
target_compile_options(thixodem_dem PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3> -fno-math-errno)
target_compile_definitions(thixodem_dem PUBLIC EIGEN_NO_DEBUG)
