target_sources(grainflow_solver PRIVATE grain_cell_map.cpp cfd_dem_coupling.cpp coupling_state.cpp coupling_step.cpp)
