cmake_minimum_required(VERSION 3.22)
project(assemble VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ASSEMBLE_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(ASSEMBLE_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(ASSEMBLE_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(ASSEMBLE_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(ASSEMBLE_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# The learned sequencer (PAST) is the only part that needs libtorch. OFF builds everything else;
# `assemble` then says in one line that train, eval and --sequencer past need assemble-learn. CI's
# sanitizer build turns it off: libtorch is not built with the sanitizers, and it saves 12
# translation units there.
option(ASSEMBLE_BUILD_LEARN "Build the learned sequencer (PAST, libtorch): assemble-learn" ON)
set(ASSEMBLE_ASSEMBLIES_DIR "${PROJECT_SOURCE_DIR}/../shared/assemblies" CACHE PATH
    "Folder of real benchmark assemblies used by the slow tests and the benchmarks")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# ---- third-party packages (all from Debian 12; see scripts/install-deps.sh) ----
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(assimp REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(Qhull REQUIRED)
# Mesh simplification before voxelising (edge collapses under a quadric error bound).
find_package(meshoptimizer REQUIRED)
# NLopt's C library config (cmake/nlopt) gives NLopt::nlopt; nlopt.hpp is header-only over it. Its
# second config folder (cmake/nlopt_cxx) holds a file of the same name: do not point CMake there.
find_package(NLopt REQUIRED)
# Debian ships only Find modules for OpenVDB. Its folder also holds a FindTBB.cmake, so it is
# appended after TBB was found through oneTBB's own config and removed again right after.
set(_assemble_vdb_module_dir /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
list(APPEND CMAKE_MODULE_PATH ${_assemble_vdb_module_dir})
find_package(OpenVDB REQUIRED)
list(REMOVE_ITEM CMAKE_MODULE_PATH ${_assemble_vdb_module_dir})
# Header-only Boost (after OpenVDB, whose Find module asks for Boost.Iostreams itself):
# Boost.Geometry's 2-D convex hull for the contact level's Ferrari–Canny bound.
find_package(Boost 1.74 REQUIRED)

include(cmake/AssembleModule.cmake)

add_subdirectory(src/assemble)

if(ASSEMBLE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(ASSEMBLE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(ASSEMBLE_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
