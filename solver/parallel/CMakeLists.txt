# grainflow_parallel: the fluid grid's Cartesian decomposition over MPI ranks, the halo exchange of its fields,
# the distributed pressure solve (hypre Struct PCG + PFMG) and the DEM on ranks (ghosts, migration with the
# contact histories, balanced cuts). Only targets that run on several ranks link it.
add_library(grainflow_parallel STATIC
  cartesian_decomposition.cpp
  distributed_coupling.cpp
  distributed_dem.cpp
  distributed_migration.cpp
  distributed_pressure_solver.cpp
  fluid_transfer.cpp
  grain_transfer.cpp
  halo_exchange.cpp
  mpi_fluid_decomposition.cpp
  owned_grains.cpp
  rank_grid.cpp
  rank_grain_reduction.cpp
  rank_ordered_sum.cpp)
target_include_directories(grainflow_parallel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_link_libraries(grainflow_parallel PUBLIC grainflow_solver MPI::MPI_CXX HYPRE::HYPRE PRIVATE grainflow_options)
