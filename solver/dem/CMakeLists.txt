# DEM engine sources (target_sources(grainflow_solver PRIVATE ...)).
target_sources(grainflow_solver PRIVATE
  material.cpp
  particles.cpp
  walls.cpp
  gate.cpp
  neighbor_list.cpp
  pair_batch.cpp
  engine.cpp
  engine_state.cpp
  packing.cpp)
