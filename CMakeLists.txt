cmake_minimum_required(VERSION 3.25)
project(grainflow VERSION 0.1.0 LANGUAGES C CXX)

# grainflow: CFD-DEM simulation service for dense granular column collapses.
# Targets: grainflow_api (api/), grainflow_solver (solver/), grainflowd (server/), grainflow (client/),
# grainflow-bench (bench/), tests (tests/, mirroring the source tree); with GRAINFLOW_MPI also
# grainflow_parallel (solver/parallel/: the fluid grid's MPI decomposition and the hypre pressure solve) and
# grainflow-bench-parallel.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRAINFLOW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRAINFLOW_TSAN "Build with ThreadSanitizer" OFF)
option(GRAINFLOW_WERROR "Treat warnings as errors" ON)
option(GRAINFLOW_FUZZ "Build only the libFuzzer targets of tests/fuzz and what they link (clang)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GrainflowWarnings)
include(GrainflowArch)
# nlohmann-json would write an enum as its integer: every enum that reaches JSON says how (the job spec's
# enumerations by name, api/include/grainflow/api/job_enums.hpp).
add_compile_definitions(JSON_DISABLE_ENUM_SERIALIZATION=1)

# The fuzz build (preset "fuzz") needs neither the solver nor the service's storage: tests/fuzz adds the api
# library and the few server sources its targets link, with the fuzzer and sanitizer flags.
if(GRAINFLOW_FUZZ)
  find_package(nlohmann_json 3.10 REQUIRED)
  find_package(Boost 1.74 REQUIRED)
  find_package(Threads REQUIRED)
  add_subdirectory(tests/fuzz)
  return()
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

# MPI (Open MPI) and hypre: only grainflow_parallel, its tests and its bench link them, so the core library,
# the daemon and the CLI build without them. ON by default where both are found; the release and debug-asan
# presets set it ON, so a CI machine without them fails at configure time instead of skipping the MPI tests.
find_package(MPI QUIET COMPONENTS C CXX)
find_package(HYPRE QUIET)
set(_gf_mpi_default OFF)
if(MPI_FOUND AND HYPRE_FOUND)
  set(_gf_mpi_default ON)
endif()
option(GRAINFLOW_MPI "Build grainflow_parallel (MPI decomposition of the fluid grid, hypre pressure solve)"
       ${_gf_mpi_default})
if(GRAINFLOW_MPI)
  find_package(MPI REQUIRED COMPONENTS C CXX)
  find_package(HYPRE REQUIRED)
endif()

add_subdirectory(api)
add_subdirectory(solver)
add_subdirectory(client)
add_subdirectory(server)
add_subdirectory(bench)
# Its own binary dir: ${CMAKE_BINARY_DIR}/dashboard is the built app (grainflowd --dashboard-dir default).
add_subdirectory(dashboard ${CMAKE_BINARY_DIR}/dashboard-cmake)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

include(GrainflowFormat)
