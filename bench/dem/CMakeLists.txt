# DEM benchmark sources: `grainflow-bench dem` (see dem_bench.cpp for the cases).
target_sources(grainflow-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/dem_bench.cpp ${CMAKE_CURRENT_SOURCE_DIR}/dem_peer.cpp)
