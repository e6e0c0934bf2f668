# Fluid solver sources (target_sources(grainflow_solver PRIVATE ...)).
