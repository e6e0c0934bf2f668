#pragma once
// Aspect-ratio sweeps: one job per ratio (and seed), keeping the column volume (as the paper's Table 1) or
// l0.
#include "routes/job_routes.hpp"

namespace grainflow::server {

void add_sweep_routes(Router& router, JobServices services);

}  // namespace grainflow::server
