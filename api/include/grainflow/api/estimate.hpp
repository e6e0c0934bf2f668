#pragma once
// Pre-flight estimates derived from a spec alone (no solver needed): grain count, grid, time steps,
// snapshots, memory and output size. The solver refines them once it has built the case.
//
// Every count is computed in floating point and saturates at count_cap (1e18, below the int64 range):
// a spec with a 1e-15 m cell or a 1e-300 s step gets a huge count that the validation limits refuse,
// never a wrapped-around negative one that slips under them.
#include <array>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "grainflow/api/job_spec.hpp"
#include "grainflow/api/physical_constants.hpp"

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
  // CFD steps, at least: end_time over the coupling interval, or over the Courant step of the free-fall
  // speed sqrt(2 g H) when the step is adaptive (0 when no fluid is solved).
  std::int64_t cfd_steps = 0;
  std::int64_t snapshots = 0;    // end_T / snapshot_interval_T + 1 (the initial state)
  std::int64_t series_rows = 0;  // end_T / series_interval_T + 1
  double output_bytes = 0.0;     // result file, upper estimate (snapshots of grains and fields, series)
  // A run on numerics.ranks MPI ranks (docs/parallel.md): memory_per_rank_bytes is rank 0's, the most of any
  // rank. Each rank holds its share of the grains and its ghosts, the grains within the ghost width G = d_max
  // + skin of a cut, all cuts counted along x over the column at the start, l0 long (the cuts follow the
  // grains, which then spread; the automatic rank grid cuts no more area than that): 3 KiB per held grain
  // (measured, estimate.cpp) x grains (1 / ranks + 2 G / l0), at most all. Rank 0 adds every grain once
  // (the gathered grains of an output) and, for a dam break, the whole fluid grid.
  std::int64_t ranks = 1;
  double ghost_width = 0.0;  // G, m
  double memory_per_rank_bytes = 0.0;
  // The collapse's wall time to end_time (an upper bound when the run may stop at rest), projected from this
  // project's measured rates (estimate.cpp, docs/scaling.md "The projected time") on projected_cores =
  // ranks x numerics.threads cores (numerics.threads 0, all cores of the machine, counts as 1: the
  // projection is for the cores the spec names). 0 for the settling grain and the dam break.
  double particle_steps = 0.0;  // grains x dem_steps
  std::int64_t projected_cores = 1;
  // The ranks' work imbalance the projection takes (max / mean over the boxes; 1 on one rank), from the rank
  // count (estimate.cpp, rank_imbalance).
  double projected_imbalance = 1.0;
  double projected_wall_s = 0.0;
};

inline constexpr double count_cap = 1e18;

// x rounded up to a count, saturated to [0, count_cap]; NaN counts as the cap (it comes from 0/0 or inf/inf).
std::int64_t saturating_count(double x);

// Rayleigh time of a sphere of radius r: pi r sqrt(rho/G) / (0.1631 nu + 0.8766), G = Y / (2 (1 + nu)).
// (Li, Xu & Thornton 2005; the form LIGGGHTS users quote.)
double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio);

SpecEstimate estimate(const JobSpec& spec);

// The estimate as the API and the CLI print it (SI units in the key names).
nlohmann::json to_json(const SpecEstimate& e);

}  // namespace grainflow::api
