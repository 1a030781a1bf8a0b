cmake_minimum_required(VERSION 3.20)
project(thixodem VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Rest & shearing time-dependent DEM for fresh concrete (Li, Cao, Guo)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ---- dependencies: Debian 12 packages only (see docs/BUILD.md / shared build notes) ----
find_package(SUNDIALS 6.4 REQUIRED CONFIG)          # CVODE (config package, no .pc)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(GSL 2.7 REQUIRED)                      # CMake's FindGSL module
find_package(HDF5 REQUIRED COMPONENTS C CXX)        # serial, via h5cc; never HDF5_PREFER_PARALLEL
find_package(tomlplusplus 3 REQUIRED CONFIG)
find_package(CLI11 2 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(NLopt 2.7 REQUIRED CONFIG)             # libnlopt-dev: BOBYQA for `thixodem calibrate`
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)  # libssl-dev: SHA-256 of the seal on every HDF5 file (io/sealed_file.hpp)
# Open MPI (libopenmpi-dev, pulled in by libsundials-dev anyway): the ranks of an ensemble
# (driver/ensemble_mpi.cpp, the only file that includes mpi.h). Optional: without it the same
# commands run their batches in one process.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  option(THIXODEM_WITH_MPI "run ensembles (thixodem calibrate) over MPI ranks" ON)
else()
  set(THIXODEM_WITH_MPI OFF CACHE BOOL "run ensembles (thixodem calibrate) over MPI ranks" FORCE)
  message(STATUS "thixodem: no MPI found; ensembles run in one process")
endif()
if(HDF5_IS_PARALLEL)
  message(FATAL_ERROR "thixodem needs the serial HDF5 (libhdf5-dev); parallel HDF5 was found")
endif()

# ---- instruction set: the build host's, as GROMACS does by default (GMX_SIMD=AUTO) ----
# The engine is built where it runs (README: one command builds and runs), so it may use the
# host's vector units and fused multiply-add: +10-14 % DEM throughput on the benchmark machine
# (bench/RESULTS.md). Results stay bit-identical run to run for a given binary and thread count;
# between a native and a generic build they differ by rounding (FMA). -DTHIXODEM_NATIVE=OFF for a
# binary that must run on other x86-64 machines.
option(THIXODEM_NATIVE "compile for the build host's CPU (-march=native)" ON)
if(THIXODEM_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native THIXODEM_HAS_MARCH_NATIVE)
  if(THIXODEM_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
    add_compile_definitions(THIXODEM_MARCH_NATIVE=1)
  else()
    message(STATUS "thixodem: the compiler does not take -march=native; generic build")
  endif()
endif()

# ---- sanitizers and fuzzing (docs/RELIABILITY.md) ----
# THIXODEM_SANITIZE=address,undefined builds every target with AddressSanitizer and
# UndefinedBehaviorSanitizer (a separate build directory: the whole suite runs under them).
# THIXODEM_FUZZ=ON (clang only) adds the libFuzzer targets of fuzz/ over the input readers and
# the checkpoint restore, themselves built with ASan + UBSan.
set(THIXODEM_SANITIZE "" CACHE STRING "comma-separated -fsanitize= list for every target (e.g. address,undefined)")
option(THIXODEM_FUZZ "build the libFuzzer targets of fuzz/ (clang)" OFF)
if(THIXODEM_FUZZ AND NOT THIXODEM_SANITIZE)
  set(THIXODEM_SANITIZE "address,undefined")
endif()
if(THIXODEM_SANITIZE)
  add_compile_options(-fsanitize=${THIXODEM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${THIXODEM_SANITIZE})
endif()
# Tests with a time limit (end-to-end scripts) get it times this factor: under ASan + UBSan the
# DEM steps run 5-16 times slower (docs/RELIABILITY.md), a limit is there to catch a hang.
if(THIXODEM_SANITIZE)
  set(THIXODEM_TIMEOUT_SCALE 8)
else()
  set(THIXODEM_TIMEOUT_SCALE 1)
endif()
function(thixodem_test_timeout test seconds)
  math(EXPR limit "${seconds} * ${THIXODEM_TIMEOUT_SCALE}")
  set_tests_properties("${test}" PROPERTIES TIMEOUT ${limit})
endfunction()
if(THIXODEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "THIXODEM_FUZZ=ON needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# ---- warnings: on and clean, applied to our own targets only ----
add_library(thixodem_warnings INTERFACE)
target_compile_options(thixodem_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wdouble-promotion
  -Wformat=2 -Wimplicit-fallthrough
  -Wno-restrict)  # GCC 12 false positive on std::string operator+ (GCC PR 105651)

# Version + git hash: regenerated at every build (cmake/git_version.cmake), so the hash is the
# commit actually built, not the one present when CMake first ran.
set(THIXODEM_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/thixodem_version.hpp)
add_custom_target(thixodem_version_header
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${THIXODEM_VERSION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/git_version.cmake
  BYPRODUCTS ${THIXODEM_VERSION_HEADER}
  COMMENT "version header (git hash)")

# Modules. Include root is the repository root: `#include "kinetics/rest_state.hpp"`.
# Dependency rule (checked by tests/module_boundaries): kinetics and dem know nothing of each
# other; coupling depends on both; io (scenario in, results out) depends on the engines' public
# headers only; driver owns the time loops (when to write, checkpoint, stop) over io's files;
# app is the command line.
add_subdirectory(kinetics)
add_subdirectory(dem)
add_subdirectory(coupling)
add_subdirectory(io)
add_subdirectory(driver)
add_subdirectory(app)

include(CTest)
if(BUILD_TESTING)
  find_package(Catch2 2 REQUIRED CONFIG)
  include(Catch)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
add_subdirectory(fuzz)  # the libFuzzer targets (THIXODEM_FUZZ) and their corpus replay (tests)
