#pragma once
// Pre-flight estimates derived from a spec alone (no solver needed): grain count, grid, time steps,
// memory. The solver refines them once it has built the case.
#include <array>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "grainflow/api/job_spec.hpp"

namespace grainflow::api {

struct SpecEstimate {
  double aspect_ratio = 0.0;      // a = h0 / l0
  double reference_height = 0.0;  // H of T = t / sqrt(H/g)
  double time_scale = 0.0;        // sqrt(H/g), s
  double end_time = 0.0;          // s
  std::int64_t grains = 0;        // phi0 l0 h0 w / mean grain volume (collapse), 1 (settling), 0 (dam break)
  double d_min = 0.0, d_max = 0.0;  // smallest and largest grain diameter, m
  double rayleigh_time = 0.0;       // of the smallest grain, s
  double dem_dt = 0.0;              // effective DEM step, s
  double dem_dt_over_rayleigh = 0.0;
  std::int64_t dem_steps = 0;           // end_time / dem_dt
  std::array<std::int64_t, 3> cells{};  // CFD grid nx, ny, nz
  std::int64_t cell_count = 0;
  bool solves_fluid = false;  // false for dry DEM-only runs
  double cell_over_d = 0.0;
  double particle_relaxation_time = 0.0;  // rho_p d^2 / (18 mu_water), s (0 when dry)
  double memory_bytes = 0.0;              // upper estimate, see estimate.cpp
};

inline constexpr double gravity = 9.81;  // m/s^2

// Rayleigh time of a sphere of radius r: pi r sqrt(rho/G) / (0.1631 nu + 0.8766), G = Y / (2 (1 + nu)).
// (Li, Xu & Thornton 2005; the form LIGGGHTS users quote.)
double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio);

SpecEstimate estimate(const JobSpec& spec);

// The estimate as the API and the CLI print it (SI units in the key names).
nlohmann::json to_json(const SpecEstimate& e);

}  // namespace grainflow::api
