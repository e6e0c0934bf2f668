#pragma once
// Job spec -> the grain-free dam break of Martin & Moyce (1952) (scenario.kind = dam_break, the `dam_break`
// preset): a water column dam_break.width x dam_break.height against the x = 0 wall of the tank, released at
// t = 0, air above, open top.
#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {

// Surge front: the furthest x where the water layer (eta_i = sum_k alpha_1 h_z, averaged over y) is at
// least one cell thick, linear between cell centres; the end wall when the layer reaches it [m].
double water_front_x(const fluid::FluidSolver& fluid);

// Residual column height at the x = 0 wall: eta of the first cell column (averaged over y) [m].
double residual_column_height(const fluid::FluidSolver& fluid);

// The scenario (make_dam_break, run_loop.hpp) runs to numerics.end_time (or end_T) and writes
// (api/result_format.md) the series t, T, T_mm = n t sqrt(g/a) (n^2 = height/a; Martin & Moyce's front time,
// t sqrt(2g/a) for the preset), tau_mm = t sqrt(g/a) (their height time), water_front_x,
// water_front_over_a, residual_height_over_height, and snapshots of alpha_water, velocity and
// pressure_dynamic on the grid.

}  // namespace grainflow::run
