target_sources(grainflow_solver PRIVATE diagnostics.cpp front.cpp rest_criterion.cpp)
