# grainflow-bench: throughput benchmarks (`grainflow-bench dem`, `fluid`, `http`), printing CSV rows.
# Each module adds its sources with target_sources(grainflow-bench PRIVATE ...) from bench/<module>/.
add_executable(grainflow-bench main.cpp)
target_include_directories(grainflow-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grainflow-bench PRIVATE grainflow_solver grainflow_options)
add_subdirectory(dem)
add_subdirectory(fluid)
add_subdirectory(http)
if(GRAINFLOW_MPI)
  add_subdirectory(parallel)
endif()
