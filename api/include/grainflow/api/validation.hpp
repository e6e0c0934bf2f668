#pragma once
// Whole-spec validation: per-parameter ranges (already enforced when parsing) plus the cross-field rules
// (column fits in the tank, water covers a submerged column, grains fit the slab, cell size against the
// grain size, time step against the Rayleigh time, grain count and memory within the service's limits).
#include <cstdint>

#include "grainflow/api/issues.hpp"
#include "grainflow/api/job_spec.hpp"

namespace grainflow::api {

// Limits a deployment puts on one job; the daemon reads them from its configuration.
struct ValidationLimits {
  std::int64_t max_grains = 5'000'000;
  std::int64_t max_cells = 50'000'000;
  double max_memory_bytes = 16.0 * 1024 * 1024 * 1024;
  double max_simulated_time_s = 600.0;
  // Derived counts (see estimate.hpp). The S1 preset at paper resolution (T = 20) estimates 7.1e5 DEM
  // steps, at least 1.1e3 CFD steps, 41 snapshots and 0.15 GB of result (grainflow spec --preset S1
  // --json): the defaults leave three orders of magnitude and more.
  std::int64_t max_dem_steps = 1'000'000'000;
  std::int64_t max_cfd_steps = 100'000'000;
  std::int64_t max_snapshots = 10'000;
  std::int64_t max_series_rows = 10'000'000;
  double max_output_bytes = 1e12;
  // numerics.ranks at most (the daemon's --max-ranks; the parameter's own range elsewhere).
  std::int64_t max_ranks = 4096;
};

SpecReport validate(const JobSpec& spec, const ValidationLimits& limits = {});

}  // namespace grainflow::api
