# grainflow-bench-parallel: the pressure solve, fluid::PressureSolver against hypre PFMG-PCG on MPI ranks.
# A binary of its own so that grainflow-bench does not link MPI.
add_executable(grainflow-bench-parallel pressure_bench.cpp)
target_link_libraries(grainflow-bench-parallel PRIVATE grainflow_parallel grainflow_options)
# grainflow-bench-parallel-vof: the VOF/MULES step on the boxes of an MPI decomposition.
add_executable(grainflow-bench-parallel-vof vof_bench.cpp)
target_link_libraries(grainflow-bench-parallel-vof PRIVATE grainflow_parallel grainflow_options)
# grainflow-bench-parallel-dem: the DEM on MPI ranks on the reference case (R ranks x 1 thread against one
# process with T threads).
add_executable(grainflow-bench-parallel-dem dem_bench.cpp)
target_link_libraries(grainflow-bench-parallel-dem PRIVATE grainflow_parallel grainflow_options)
# grainflow-bench-parallel-fluid: the whole fluid step (PISO + VOF) on the boxes of an MPI decomposition.
add_executable(grainflow-bench-parallel-fluid fluid_bench.cpp)
target_link_libraries(grainflow-bench-parallel-fluid PRIVATE grainflow_parallel grainflow_options)
# grainflow-bench-parallel-balance: the work imbalance of the cuts a run on R ranks would place, through a whole
# collapse run in one process (no MPI: it measures the work counts of any rank grid without its ranks).
add_executable(grainflow-bench-parallel-balance balance_bench.cpp)
target_link_libraries(grainflow-bench-parallel-balance PRIVATE grainflow_run grainflow_options)
