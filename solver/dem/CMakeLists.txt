# DEM engine sources (target_sources(grainflow_solver PRIVATE ...)).
