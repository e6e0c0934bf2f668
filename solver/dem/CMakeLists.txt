# DEM engine sources (target_sources(grainflow_solver PRIVATE ...)).
target_sources(grainflow_solver PRIVATE
  material.cpp
  particles.cpp
  walls.cpp
  gate.cpp
  neighbor_list.cpp
  pair_batch.cpp
  engine.cpp
  force_schedule.cpp
  force_loop/kick_drift.cpp
  force_loop/pair_collect.cpp
  force_loop/pair_scatter.cpp
  force_loop/wall_contacts.cpp
  engine_state.cpp
  packing.cpp
  domain_cuts.cpp)
