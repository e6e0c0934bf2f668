#pragma once
// Mapping of a job spec onto the DEM engine's configuration (packing and collapse).
#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/packing.hpp"

namespace grainflow::run {

// The effective DEM time step: numerics.dem_dt, or dem_dt_rayleigh_fraction x the Rayleigh time.
double dem_time_step(const api::JobSpec& spec);

// The spec's grain-grain and grain-wall (and grain-gate) interactions, and its contact law's normal part.
dem::Interaction grain_grain_interaction(const api::JobSpec& spec);
dem::Interaction grain_wall_interaction(const api::JobSpec& spec);
dem::NormalModel normal_model(const api::JobSpec& spec);

dem::PackingConfig packing_config(const api::JobSpec& spec, int threads);

// The spec's DEM step, neighbour skin, thread count and tank box (all runs with grains) into `e`.
void set_tank_and_step(dem::EngineConfig& e, const api::JobSpec& spec, int threads);

// The collapse: the packed column in the full tank, the gate lifted (or removed) from t = 0.
dem::EngineConfig collapse_config(const api::JobSpec& spec, const dem::PackingConfig& packing, int threads);

// Throws std::invalid_argument naming every spec feature this engine build cannot run yet.
void check_supported(const api::JobSpec& spec);

}  // namespace grainflow::run
