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
};

SpecReport validate(const JobSpec& spec, const ValidationLimits& limits = {});

}  // namespace grainflow::api
