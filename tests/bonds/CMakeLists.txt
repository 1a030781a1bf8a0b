# Parallel bonds and rigid clumps (issue 4): the components (phase 1) and their engine
# integration (phase 2). docs/BONDS_CLUMPS.md, "Build".
#
# The dem sources of issue 4 belong in thixodem_dem (dem/CMakeLists.txt) and the io source in
# thixodem_io (io/CMakeLists.txt), both owned by others. Until they are listed there, this file
# builds whatever is missing as its own static libraries; once a library lists all of them,
# thixodem_dem_bonds / thixodem_io_bonds become aliases of it, so the move is an edit of
# dem/CMakeLists.txt and io/CMakeLists.txt only (no second edit here, no duplicate symbols).
function(_thixodem_missing_sources out target)
  set(missing ${ARGN})
  if(TARGET ${target})
    get_target_property(_type ${target} TYPE)
    if(NOT _type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(_sources ${target} SOURCES)
      set(missing "")
      foreach(s IN LISTS ARGN)
        get_filename_component(_name ${s} NAME)
        string(REPLACE "." "\\." _pattern "${_name}")
        if(NOT "${_sources}" MATCHES "(^|;|/)${_pattern}(;|$)")
          list(APPEND missing ${s})
        endif()
      endforeach()
    endif()
  endif()
  set(${out} ${missing} PARENT_SCOPE)
endfunction()

set(_root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
_thixodem_missing_sources(_dem_missing thixodem_dem
  ${_root}/dem/parallel_bond.cpp ${_root}/dem/clump_body.cpp
  ${_root}/dem/bond_network.cpp ${_root}/dem/clump_system.cpp)
if(NOT _dem_missing)
  add_library(thixodem_dem_bonds ALIAS thixodem_dem)
else()
  add_library(thixodem_dem_bonds STATIC ${_dem_missing})
  target_include_directories(thixodem_dem_bonds PUBLIC ${_root})
  target_link_libraries(thixodem_dem_bonds PUBLIC thixodem_dem Eigen3::Eigen OpenMP::OpenMP_CXX
                        PRIVATE thixodem_warnings)
  # same optimisation as the engine: the bond pass is a hot loop
  target_compile_options(thixodem_dem_bonds PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
endif()

_thixodem_missing_sources(_io_missing thixodem_io ${_root}/io/bonds_clumps_h5.cpp)
if(NOT _io_missing)
  add_library(thixodem_io_bonds ALIAS thixodem_io)
else()
  add_library(thixodem_io_bonds STATIC ${_io_missing})
  target_link_libraries(thixodem_io_bonds PUBLIC thixodem_io thixodem_dem_bonds HDF5::HDF5
                        PRIVATE thixodem_warnings)
endif()

add_executable(test_bonds
  test_bond_law.cpp
  test_bond_rotation.cpp
  test_bond_dynamics.cpp
  test_clump_body.cpp
  test_clump_dynamics.cpp
  test_hot_path.cpp
  test_engine_bonds.cpp
  test_engine_clumps.cpp
  test_engine_checkpoint.cpp)
target_link_libraries(test_bonds PRIVATE thixodem_io_bonds thixodem_dem_bonds
                      Catch2::Catch2WithMain thixodem_warnings)
catch_discover_tests(test_bonds TEST_PREFIX "bonds: ")

# Micro-benchmark of the per-step bond law (not a test; build with --target bench_bond_step).
add_executable(bench_bond_step EXCLUDE_FROM_ALL bench_bond_step.cpp)
target_link_libraries(bench_bond_step PRIVATE thixodem_dem_bonds thixodem_warnings)

# Bonded / unbonded speed of the standard bench scene (not a test; --target bench_bonded_scene).
add_executable(bench_bonded_scene EXCLUDE_FROM_ALL bench_bonded_scene.cpp)
target_link_libraries(bench_bonded_scene PRIVATE thixodem_dem_bonds thixodem_warnings)
