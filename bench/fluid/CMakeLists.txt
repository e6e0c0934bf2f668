# fluid benchmark sources
target_sources(grainflow-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fluid_bench.cpp)
