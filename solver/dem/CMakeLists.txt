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
  grain_exchange.cpp
  packing.cpp
  packing_checkpoint.cpp
  quench.cpp
  domain_cuts.cpp)
# The force loop's schedule and its passes as one translation unit (the schedule can then inline them).
option(GRAINFLOW_UNITY_FORCE_LOOP "compile the DEM force schedule and its passes as one translation unit" OFF)
if(GRAINFLOW_UNITY_FORCE_LOOP)
  set_source_files_properties(force_schedule.cpp force_loop/kick_drift.cpp force_loop/pair_collect.cpp
                              force_loop/pair_scatter.cpp force_loop/wall_contacts.cpp
                              PROPERTIES UNITY_GROUP dem_force_loop)
  set_target_properties(grainflow_solver PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
endif()
