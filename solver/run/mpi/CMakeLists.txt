# grainflow_run_mpi: a job run on MPI ranks (run_on_ranks.hpp), rank 0 running the run loop of grainflow_run
# and the grains spread over all ranks by grainflow_parallel. `grainflow run` links it when built with MPI.
add_library(grainflow_run_mpi STATIC run_on_ranks.cpp)
target_link_libraries(grainflow_run_mpi PUBLIC grainflow_run grainflow_parallel PRIVATE grainflow_options)
