# MPI tests of grainflow_parallel (label mpi), each executable run by mpirun on 1, 2, 3 and 4 ranks
# (--oversubscribe: CI has 2 cores). They run in the release stage of deploy/test.sh only: the debug-asan
# test preset selects the `unit` label, and LeakSanitizer reports Open MPI's own allocations (MPI_Init's, e.g.
# ompi_op_base_op_select, never freed by MPI_Finalize) in any MPI program. Built with debug-asan they pass with
# ASAN_OPTIONS=detect_leaks=0 on 1–4 ranks (no address or undefined-behaviour error).
add_executable(test_parallel_mpi
  mpi_gtest_main.cpp
  test_coupling_on_ranks.cpp
  test_distributed_dem.cpp
  test_distributed_pressure_solver.cpp
  test_distributed_vof.cpp
  test_fluid_decomposition.cpp
  test_fluid_solver_on_ranks.cpp
  test_halo_exchange.cpp
  test_rank_grain_reduction.cpp
  test_rank_grid.cpp)
target_link_libraries(test_parallel_mpi PRIVATE grainflow_parallel grainflow_options GTest::gtest)

# Open MPI refuses to start as root without these (CI runs as root); they change nothing for other users.
set(_gf_mpi_env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1)
foreach(np 1 2 3 4)
  add_test(NAME ParallelMpi.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:test_parallel_mpi> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(ParallelMpi.np${np} PROPERTIES LABELS mpi TIMEOUT 120 PROCESSORS 2
                       ENVIRONMENT "${_gf_mpi_env}")
endforeach()

# (slow label) The DEM on 4 ranks through a whole column collapse: the imbalance against its goal.
add_executable(test_parallel_mpi_slow mpi_gtest_main.cpp test_distributed_dem_slow.cpp)
target_link_libraries(test_parallel_mpi_slow PRIVATE grainflow_parallel grainflow_options GTest::gtest)
add_test(NAME ParallelMpiSlow.np4
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 4 --oversubscribe ${MPIEXEC_PREFLAGS}
                 $<TARGET_FILE:test_parallel_mpi_slow> ${MPIEXEC_POSTFLAGS})
set_tests_properties(ParallelMpiSlow.np4 PROPERTIES LABELS "mpi;slow" TIMEOUT 3600 PROCESSORS 2
                     ENVIRONMENT "${_gf_mpi_env}")
