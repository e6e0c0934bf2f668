#include "grainflow/api/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace grainflow::api {
namespace {

// Memory model (upper estimate until the solver measures its own): per grain the state arrays
// (position, velocity, angular velocity, force, torque, old position, radius, mass, inertia, strip: ~21
// doubles), a Verlet list of ~40 neighbours (4-byte indices) and ~12 contacts of tangential history
// (3 doubles + partner index): ~168 + 160 + 300 bytes, rounded up to 1 KiB for allocator slack.
// Per CFD cell ~40 doubles (velocities, fluxes, pressure, VOF fields, solver work vectors).
constexpr double bytes_per_grain = 1024.0;
constexpr double bytes_per_cell = 40.0 * 8.0;
// Result file: a snapshot stores per grain position, velocity, radius and strip (8 doubles) and per cell
// the solid fraction, its ratio to phi0, the velocity, pressure and VOF fields (8 doubles); a series row
// about 16 doubles.
constexpr double snapshot_bytes_per_grain = 8.0 * 8.0;
constexpr double snapshot_bytes_per_cell = 8.0 * 8.0;
constexpr double bytes_per_series_row = 16.0 * 8.0;

double cells_along(double length, double cell) {
  return std::max(1.0, std::round(length / cell));
}

}  // namespace

std::int64_t saturating_count(double x) {
  if (std::isnan(x) || x >= count_cap) return static_cast<std::int64_t>(count_cap);
  if (x <= 0.0) return 0;
  return static_cast<std::int64_t>(std::ceil(x));
}

double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio) {
  const double shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) / (0.1631 * poisson_ratio + 0.8766);
}

SpecEstimate estimate(const JobSpec& s) {
  SpecEstimate e;
  const scenario_kind kind = s.scenario.kind;
  e.aspect_ratio = s.column.h0 / s.column.l0;
  e.reference_height = kind == scenario_kind::collapse    ? s.column.h0
                       : kind == scenario_kind::dam_break ? s.dam_break.height
                                                          : std::max(s.fluid.depth, s.grains.diameter);
  e.time_scale = std::sqrt(e.reference_height / physical_constants::gravity);
  e.end_time = s.numerics.end_time ? *s.numerics.end_time : s.numerics.end_T * e.time_scale;

  e.d_min = s.grains.diameter * (1.0 - s.grains.size_spread);
  e.d_max = s.grains.diameter * (1.0 + s.grains.size_spread);
  if (kind == scenario_kind::collapse) {
    // Mean volume of a sphere whose diameter is uniform on [d(1-s), d(1+s)]:
    // E[d^3] = d^3 (1 + s^2), so V = pi/6 d^3 (1 + s^2).
    const double spread = s.grains.size_spread;
    const double mean_volume =
        std::numbers::pi / 6.0 * std::pow(s.grains.diameter, 3) * (1.0 + spread * spread);
    e.grains =
        saturating_count(std::round(s.column.phi0 * s.column.l0 * s.column.h0 * s.tank.width / mean_volume));
  } else if (kind == scenario_kind::settling) {
    e.grains = 1;
  }

  if (e.grains > 0) {
    e.rayleigh_time =
        rayleigh_time(0.5 * e.d_min, s.grains.density, s.grains.youngs_modulus, s.grains.poisson_ratio);
    e.dem_dt = s.numerics.dem_dt ? *s.numerics.dem_dt : s.numerics.dem_dt_rayleigh_fraction * e.rayleigh_time;
    e.dem_dt_over_rayleigh = e.dem_dt / e.rayleigh_time;
    e.dem_steps = saturating_count(e.end_time / e.dem_dt);
  }

  e.solves_fluid = kind != scenario_kind::collapse || s.fluid.depth > 0.0 || s.fluid.air_in_dry_runs;
  if (e.solves_fluid) {
    const double h = s.numerics.cell_size;
    const double nx = cells_along(s.tank.length, h), ny = cells_along(s.tank.width, h),
                 nz = cells_along(s.tank.height, h);
    e.cells = {saturating_count(nx), saturating_count(ny), saturating_count(nz)};
    e.cell_count = saturating_count(nx * ny * nz);
    // The adaptive step obeys dt <= max_courant h / |u|; the free-fall speed from the reference height
    // is the speed the collapse or the dam break reaches, so fewer steps than this cannot be taken.
    const double free_fall_speed = std::sqrt(2.0 * physical_constants::gravity * e.reference_height);
    const double cfd_dt = s.numerics.coupling_interval ? *s.numerics.coupling_interval
                                                       : s.numerics.max_courant * h / free_fall_speed;
    e.cfd_steps = saturating_count(e.end_time / cfd_dt);
    if (e.grains > 0) {
      e.cell_over_d = h / e.d_max;
      e.particle_relaxation_time =
          s.grains.density * s.grains.diameter * s.grains.diameter / (18.0 * s.fluid.water_viscosity);
    }
  }
  e.memory_bytes =
      bytes_per_grain * static_cast<double>(e.grains) + bytes_per_cell * static_cast<double>(e.cell_count);
  e.ranks = s.numerics.ranks;
  e.ghost_width = e.d_max + s.numerics.neighbor_skin * s.grains.diameter;
  const double rank_share = std::min(
      1.0, 1.0 / static_cast<double>(e.ranks) + (e.ranks > 1 ? 2.0 * e.ghost_width / s.column.l0 : 0.0));
  e.memory_per_rank_bytes =
      e.ranks > 1 ? bytes_per_grain * static_cast<double>(e.grains) * rank_share : e.memory_bytes;
  const double end_T = e.end_time / e.time_scale;
  e.snapshots = saturating_count(std::floor(end_T / s.output.snapshot_interval_T) + 1.0);
  e.series_rows = saturating_count(std::floor(end_T / s.output.series_interval_T) + 1.0);
  e.output_bytes =
      static_cast<double>(e.snapshots) * (snapshot_bytes_per_grain * static_cast<double>(e.grains) +
                                          snapshot_bytes_per_cell * static_cast<double>(e.cell_count)) +
      bytes_per_series_row * static_cast<double>(e.series_rows);
  return e;
}

nlohmann::json to_json(const SpecEstimate& e) {
  return {{"aspect_ratio", e.aspect_ratio},
          {"reference_height_m", e.reference_height},
          {"time_scale_s", e.time_scale},
          {"end_time_s", e.end_time},
          {"grains", e.grains},
          {"d_min_m", e.d_min},
          {"d_max_m", e.d_max},
          {"rayleigh_time_s", e.rayleigh_time},
          {"dem_dt_s", e.dem_dt},
          {"dem_dt_over_rayleigh", e.dem_dt_over_rayleigh},
          {"dem_steps", e.dem_steps},
          {"cells", e.cells},
          {"cell_count", e.cell_count},
          {"solves_fluid", e.solves_fluid},
          {"cell_over_d", e.cell_over_d},
          {"particle_relaxation_time_s", e.particle_relaxation_time},
          {"memory_bytes", e.memory_bytes},
          {"cfd_steps", e.cfd_steps},
          {"snapshots", e.snapshots},
          {"series_rows", e.series_rows},
          {"output_bytes", e.output_bytes},
          {"ranks", e.ranks},
          {"ghost_width_m", e.ghost_width},
          {"memory_per_rank_bytes", e.memory_per_rank_bytes}};
}

}  // namespace grainflow::api
