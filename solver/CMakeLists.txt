# grainflow_solver: the physics library (DEM, fluid, coupling, collapse runs).
# It knows nothing of HTTP, SQLite or the service's file layout.
add_library(grainflow_solver STATIC build_info.cpp)
target_include_directories(grainflow_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grainflow_solver PUBLIC grainflow_options grainflow_physical_constants OpenMP::OpenMP_CXX
                      Eigen3::Eigen)
string(TOUPPER "${CMAKE_BUILD_TYPE}" _gf_bt)
set_source_files_properties(build_info.cpp PROPERTIES COMPILE_DEFINITIONS
  "GRAINFLOW_VERSION=\"${PROJECT_VERSION}\";GRAINFLOW_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";GRAINFLOW_CXX_FLAGS=\"${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_gf_bt}}\"")
# Each module adds its own sources with target_sources(grainflow_solver PRIVATE ...).
add_subdirectory(dem)
add_subdirectory(fluid)
add_subdirectory(mapping)
add_subdirectory(coupling)
add_subdirectory(collapse)
add_subdirectory(io)
add_subdirectory(run)
# The contact law as SIMD lanes (dem/pair_batch.hpp) needs two promises that change no result:
# -fno-math-errno (std::sqrt sets no errno: a negative argument still gives NaN, nothing reads errno) and
# -fno-trapping-math (no floating-point traps are enabled, so both outcomes of the Coulomb and rolling caps
# may be computed and one selected). Neither allows reassociation or contraction; the rounding stays IEEE's.
target_compile_options(grainflow_solver PRIVATE -fno-math-errno -fno-trapping-math)
# grainflow_parallel: the MPI side of the fluid (decomposition, halo exchange, hypre pressure solve), a
# library of its own so that grainflow_solver and its users do not depend on MPI.
if(GRAINFLOW_MPI)
  add_subdirectory(parallel)
  add_subdirectory(run/mpi)
endif()
