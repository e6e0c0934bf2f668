# A job run on MPI ranks (solver/run/mpi) against one process, by mpirun on 2, 3 and 4 ranks (label mpi;
# --oversubscribe: CI has 2 cores). Open MPI refuses to start as root without the two OMPI_ALLOW variables (CI
# runs as root); they change nothing for other users.
add_executable(test_run_on_ranks ${PROJECT_SOURCE_DIR}/tests/solver/parallel/mpi_gtest_main.cpp
               test_run_on_ranks.cpp)
target_link_libraries(test_run_on_ranks PRIVATE grainflow_run_mpi grainflow_options GTest::gtest)
target_compile_definitions(test_run_on_ranks PRIVATE GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
foreach(np 2 3 4)
  add_test(NAME RunOnRanks.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:test_run_on_ranks> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(RunOnRanks.np${np} PROPERTIES LABELS mpi TIMEOUT 600 PROCESSORS 2
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1")
endforeach()
