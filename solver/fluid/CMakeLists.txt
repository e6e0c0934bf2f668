# Fluid solver sources (target_sources(grainflow_solver PRIVATE ...)).
target_sources(grainflow_solver PRIVATE
  boundary.cpp
  decomposition.cpp
  fluid_solver.cpp
  fluid_state.cpp
  momentum.cpp
  pressure_solver.cpp
  time_step.cpp
  vof.cpp)
