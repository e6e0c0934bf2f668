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
// A grain held by a rank of a run on ranks (owned or ghost): the engine's ~1 KiB plus the buffers the DEM on
// ranks keeps between migrations (its grains and contacts as the owned set, the packed records sent and
// received, the received set and the engine state built from it, reused rather than faulted in again; the
// gathers share them). Measured (docs/scaling.md): the full-width D1 packing (1.09 M grains) on 2 ranks
// peaked at 1.6 KB per grain held on rank 1 over 66 000 steps of its fill, and its collapse (from a tiled
// packing of the same column) at 2.2 KB; taken as 3 KiB, above both, as a memory estimate should be.
constexpr double bytes_per_grain_on_ranks = 3072.0;
constexpr double gathered_bytes_per_grain = 256.0;
constexpr double bytes_per_cell = 40.0 * 8.0;
// Result file: a snapshot stores per grain position, velocity, radius and strip (8 doubles) and per cell
// the solid fraction, its ratio to phi0, the velocity, pressure and VOF fields (8 doubles); a series row
// about 16 doubles.
constexpr double snapshot_bytes_per_grain = 8.0 * 8.0;
constexpr double snapshot_bytes_per_cell = 8.0 * 8.0;
constexpr double bytes_per_series_row = 16.0 * 8.0;

// Projected wall time (docs/scaling.md, "The projected time"). Rates of this project's 2-core development
// machine: the whole D1 paper-resolution run on 2 threads, list rebuilds, walls, gate and outputs included,
// 9.47e6 particle-steps/s, so 4.735e6 per core (docs/validation.md, "Time to solution"); the coupling adds
// 3 % at paper resolution (S1: void fraction, forces and fluid 128 s beside 3771 s of DEM). On ranks each
// rank computes its share of the grains and its ghosts (held_share below), a ghost at 0.47 of a grain's cost
// (a rank's list leaves out the pairs of two ghosts; measured, docs/scaling.md "A scaling model"), and pays
// the migrations: 0.41 us per grain it holds (a migration in place costs 5.5 particle-steps of the 1-thread
// rate per grain held, at that machine's 1.33e7 particle-steps/s), one migration every 120 steps, and the
// pass for the migration test after every step (0.038 particle-steps per grain held, at the same rate).
constexpr double particle_steps_per_core_s = 9.47e6 / 2.0;
constexpr double coupling_overhead = 1.03;
constexpr double migration_s_per_grain_step = 0.41e-6 / 120.0 + 0.038 / 1.33e7;
constexpr double ghost_compute_weight = 0.47;

// The work imbalance of the boxes (max / mean) on `ranks` ranks: the run goes at the pace of its fullest box.
// Step-weighted means measured through the walled D1 collapse at coarse resolution (d = 2.4 mm, the cuts
// re-placed at each list rebuild; docs/scaling.md "The work imbalance"):
// - A dry run cuts per slab (each x slab its own y planes): 1 + 0.033 R / sqrt(N) for N grains. What remains
//   grows in proportion to the boxes and falls with the grain size like a count fluctuation. Measured
//   1.0019, 1.0081, 1.0294 on 16, 64 and 256 boxes of the full-width tank (40 262 grains), and on 8, 16 and
//   32 boxes of the 0.05 m tank 1.0017, 1.0035, 1.0072 at 2.4 mm (20 131 grains) and 1.0009, 1.0020, 1.0033
//   at 1.6 mm (67 943). The form lies above all nine, by at most 0.0127 (256 boxes) and 0.0024 elsewhere.
// - A run with water or air keeps the fluid grid's brick of boxes: 1 + 0.0196 (R / 16)^0.62, fitted to 1.020,
//   1.046 and 1.108 on 16, 64 and 256 boxes of the full-width tank (1.020, 1.047, 1.109 by the form). It
//   does not fall with the grain count: a finer packing measured only a little less (the 0.05 m tank on 8,
//   16 and 32 boxes: 1.0066, 1.0138, 1.0282 at 2.4 mm, 1.0042, 1.0100, 1.0253 at 1.6 mm), so the form,
//   above both, errs high for the paper's grains and on few ranks.
double rank_imbalance(std::int64_t ranks, double grains, bool brick) {
  if (ranks <= 1) return 1.0;
  const double r = static_cast<double>(ranks);
  if (brick) return 1.0 + 0.0196 * std::pow(r / 16.0, 0.62);
  return 1.0 + 0.033 * r / std::sqrt(std::max(grains, 1.0));
}

double cells_along(double length, double cell) {
  return std::max(1.0, std::round(length / cell));
}

// The grains a rank holds, as a share of all: its own and its ghosts, these counted `ghost_weight` times.
// The rank grid px x py = ranks asked for (numerics.ranks_x, ranks_y), else the one with the least cut
// length over the column (l0 x width), as DistributedDem chooses it; the ghosts of a cut are the grains
// within the ghost width G on either side, 2 G x cut length x h0 at phi0, shared by the ranks.
double held_share(const JobSpec& s, const SpecEstimate& e, double ghost_weight) {
  const auto ranks = static_cast<double>(e.ranks);
  if (e.ranks <= 1) return 1.0;
  const double l = s.column.l0, w = s.tank.width;
  const auto cut_of = [&](std::int64_t px, std::int64_t py) {
    return static_cast<double>(px - 1) * w + static_cast<double>(py - 1) * l;
  };
  double cut = (ranks - 1.0) * w;  // px = ranks, py = 1
  if (s.numerics.ranks_x > 0 && s.numerics.ranks_x * s.numerics.ranks_y == e.ranks)
    cut = cut_of(s.numerics.ranks_x, s.numerics.ranks_y);
  else
    for (std::int64_t px = 1; px <= e.ranks; ++px)
      if (e.ranks % px == 0) cut = std::min(cut, cut_of(px, e.ranks / px));
  return std::min(1.0, 1.0 / ranks + ghost_weight * 2.0 * e.ghost_width * cut / (ranks * l * w));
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
  e.memory_per_rank_bytes = e.ranks > 1 ? (bytes_per_grain_on_ranks * rank_share + gathered_bytes_per_grain) *
                                                  static_cast<double>(e.grains) +
                                              bytes_per_cell * static_cast<double>(e.cell_count)
                                        : e.memory_bytes;
  e.particle_steps = static_cast<double>(e.grains) * static_cast<double>(e.dem_steps);
  e.projected_cores = e.ranks * std::max<std::int64_t>(1, s.numerics.threads);
  if (e.grains > 0 && kind == scenario_kind::collapse) {
    const auto threads = static_cast<double>(std::max<std::int64_t>(1, s.numerics.threads));
    const auto grains = static_cast<double>(e.grains);
    const double computed_per_rank = grains * held_share(s, e, ghost_compute_weight);
    const double held_per_rank = grains * held_share(s, e, 1.0);
    e.projected_imbalance = rank_imbalance(e.ranks, grains, e.solves_fluid);
    const double step_s = computed_per_rank * e.projected_imbalance / (particle_steps_per_core_s * threads) *
                              (e.solves_fluid ? coupling_overhead : 1.0) +
                          (e.ranks > 1 ? held_per_rank * migration_s_per_grain_step : 0.0);
    e.projected_wall_s = step_s * static_cast<double>(e.dem_steps);
  }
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
  return {
      {"aspect_ratio", e.aspect_ratio},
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
      {"memory_per_rank_bytes", e.memory_per_rank_bytes},
      {"projected_imbalance", e.projected_imbalance},
      {"particle_steps", e.particle_steps},
      {"projected_cores", e.projected_cores},
      {"projected_wall_s", e.projected_wall_s > 0.0 ? nlohmann::json(e.projected_wall_s) : nlohmann::json()}};
}

}  // namespace grainflow::api
