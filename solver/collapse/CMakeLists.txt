target_sources(grainflow_solver PRIVATE diagnostics.cpp)
