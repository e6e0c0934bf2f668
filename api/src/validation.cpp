#include "grainflow/api/validation.hpp"

#include <cmath>
#include <sstream>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/parameter.hpp"
#include "grainflow/api/spec_io.hpp"

namespace grainflow::api {
namespace {

std::string m(double v) {
  return format_value(nlohmann::json(v), "m");
}
std::string num(double v) {
  return format_value(nlohmann::json(v), "");
}
std::string percent(double fraction) {
  std::ostringstream os;
  os.precision(3);
  os << 100.0 * fraction << "%";
  return os.str();
}

// Every rule is an independent check; all violations are reported together.
void check_collapse(const JobSpec& s, const SpecEstimate& e, SpecReport& r) {
  const double d_max = e.d_max;
  if (s.column.l0 + s.gate.thickness >= s.tank.length)
    r.error("column.l0", "column.l0: " + m(s.column.l0) + " plus gate.thickness " + m(s.gate.thickness) +
                             " does not fit in tank.length " + m(s.tank.length) +
                             "; the grains need room to run out");
  if (s.column.h0 >= s.tank.height)
    r.error("column.h0", "column.h0: " + m(s.column.h0) + " is not below tank.height " + m(s.tank.height));
  if (s.column.l0 < 4.0 * d_max)
    r.error("column.l0", "column.l0: " + m(s.column.l0) +
                             " holds fewer than 4 grains of the largest diameter " + m(d_max) +
                             "; make it at least " + m(4.0 * d_max));
  if (s.column.h0 < 4.0 * d_max)
    r.error("column.h0", "column.h0: " + m(s.column.h0) +
                             " holds fewer than 4 grains of the largest diameter " + m(d_max) +
                             "; make it at least " + m(4.0 * d_max));
  if (s.tank.sides == tank_sides::periodic) {
    if (s.tank.width < 2.0 * d_max)
      r.error("tank.width", "tank.width: a periodic slab of " + m(s.tank.width) +
                                " is narrower than two of the largest grains (" + m(2.0 * d_max) +
                                "); a grain would touch its own periodic image");
    else if (s.tank.width < 5.0 * s.grains.diameter - 1e-12)
      r.warn("tank.width", "tank.width: a periodic slab of " + m(s.tank.width) + " is narrower than 5 d (" +
                               m(5.0 * s.grains.diameter) + "); the packing will be ordered by the slab");
  } else if (s.tank.width < d_max) {
    r.error("grains.diameter", "grains.diameter: the largest grain " + m(d_max) +
                                   " is larger than tank.width " + m(s.tank.width));
  }
  if (s.fluid.depth > 0.0) {
    if (s.fluid.depth < s.column.h0)
      r.error("fluid.depth",
              "fluid.depth: " + m(s.fluid.depth) + " is below column.h0 " + m(s.column.h0) +
                  "; a submerged run needs the water to cover the column (or 0 for a dry run)");
    if (s.fluid.depth >= s.tank.height)
      r.error("fluid.depth", "fluid.depth: " + m(s.fluid.depth) + " is not below tank.height " +
                                 m(s.tank.height) + "; the free surface needs air above it");
  }
  if (s.column.fill_friction && *s.column.fill_friction > s.grains.friction)
    r.warn("column.fill_friction",
           "column.fill_friction: " + num(*s.column.fill_friction) + " is above grains.friction " +
               num(s.grains.friction) +
               "; filling with more friction gives a looser packing than phi0 may need");
}

void check_settling(const JobSpec& s, const SpecEstimate& e, SpecReport& r) {
  if (s.fluid.depth <= 0.0)
    r.error("fluid.depth", "fluid.depth: settling needs water below the grain, got " + m(s.fluid.depth));
  const double top = s.fluid.depth + s.settling.release_height + 0.5 * e.d_max;
  if (top >= s.tank.height)
    r.error("settling.release_height",
            "settling.release_height: the grain's top at " + m(top) +
                " (fluid.depth + release_height + d/2) is not inside tank.height " + m(s.tank.height));
  if (e.d_max >= s.tank.width || e.d_max >= s.tank.length)
    r.error("grains.diameter",
            "grains.diameter: " + m(e.d_max) + " does not fit in the tank's cross-section");
}

void check_dam_break(const JobSpec& s, SpecReport& r) {
  if (s.dam_break.width >= s.tank.length)
    r.error("dam_break.width", "dam_break.width: " + m(s.dam_break.width) + " is not below tank.length " +
                                   m(s.tank.length) + "; the surge needs room to run");
  if (s.dam_break.height >= s.tank.height)
    r.error("dam_break.height",
            "dam_break.height: " + m(s.dam_break.height) + " is not below tank.height " + m(s.tank.height));
  if (s.fluid.depth >= s.tank.height)
    r.error("fluid.depth",
            "fluid.depth: " + m(s.fluid.depth) + " is not below tank.height " + m(s.tank.height));
}

// numerics.ranks: what runs on ranks (the collapse, the dam break), the limit, and a rank grid px x py =
// ranks that fits (numerics.ranks_x x ranks_y when asked for, both set and their product the ranks; else some
// factorisation): for the dry collapse every box at least one ghost width G wide (parallel::DistributedDem's
// condition: px <= L / G and py <= W / G, each at least 1); for the dam break and a collapse in water or air
// (whose grains run on the fluid's boxes) every box of the fluid grid at least 3 cells wide along a cut
// (kGhost + 1 = parallel::MpiFluidDecomposition::kMinCutWidth: a halo of two layers never reaches past the
// neighbour box).
void check_ranks(const JobSpec& s, const SpecEstimate& e, const ValidationLimits& limits, SpecReport& r) {
  const std::int64_t ranks = s.numerics.ranks;
  // numerics.ranks_x, ranks_y: a rank grid asked for, both or neither, whose boxes are the ranks.
  const std::int64_t gx = s.numerics.ranks_x, gy = s.numerics.ranks_y;
  const bool grid_asked = gx > 0 || gy > 0;
  if ((gx > 0) != (gy > 0)) {
    const char* given = gx > 0 ? "numerics.ranks_x" : "numerics.ranks_y";
    const char* missing = gx > 0 ? "numerics.ranks_y" : "numerics.ranks_x";
    r.error(missing, std::string(missing) + ": 0 (chosen by the run) while " + given + " is " +
                         std::to_string(gx > 0 ? gx : gy) +
                         "; set both (their product numerics.ranks) or neither");
    return;
  }
  if (grid_asked && gx * gy != ranks) {
    r.error("numerics.ranks_x", "numerics.ranks_x: the rank grid " + std::to_string(gx) + " x " +
                                    std::to_string(gy) + " (ranks_x x ranks_y) = " + std::to_string(gx * gy) +
                                    " boxes, not the numerics.ranks of " + std::to_string(ranks) +
                                    " (one box per rank)");
    return;
  }
  if (ranks <= 1) return;
  const std::string asked = "numerics.ranks: " + std::to_string(ranks);
  if (ranks > limits.max_ranks) {
    r.error("numerics.ranks", asked + " is above this server's limit of " + std::to_string(limits.max_ranks) +
                                  " rank" + (limits.max_ranks == 1 ? "" : "s") + " per job");
    return;
  }
  const bool dam_break = s.scenario.kind == scenario_kind::dam_break;
  if (!dam_break && s.scenario.kind != scenario_kind::collapse) {
    r.error("numerics.ranks",
            asked + ": only the collapse and the dam break run on several ranks in this build (" +
                "scenario.kind = " + std::string(enum_name(s.scenario.kind)) +
                " runs on one process); use 1");
    return;
  }
  // A grid asked for must fit itself; else some px x py = ranks must.
  const auto fits = [ranks, grid_asked, gx, gy](std::int64_t nx, std::int64_t ny) {
    if (grid_asked) return gx <= nx && gy <= ny;
    for (std::int64_t px = 1; px <= ranks; ++px)
      if (ranks % px == 0 && px <= nx && ranks / px <= ny) return true;
    return false;
  };
  // A grid asked for that does not fit is that grid's error, else the rank count's.
  const std::string grid_field = grid_asked ? "numerics.ranks_x" : "numerics.ranks";
  const std::string cut_by =
      grid_asked ? "numerics.ranks_x: the rank grid " + std::to_string(gx) + " x " + std::to_string(gy)
                 : asked + " ranks";
  const std::string grids = grid_asked ? "" : ", px x py = ranks";
  // A collapse in water or air: the grains run on the fluid's boxes, so both conditions hold (a box of 3
  // cells is wider than the ghost width whenever the cells are wider than a grain, as validation wants).
  const bool coupled = !dam_break && e.solves_fluid;
  if (coupled && 3.0 * s.numerics.cell_size < e.ghost_width) {
    r.error("numerics.ranks", asked + ": a fluid box of 3 cells (" + m(3.0 * s.numerics.cell_size) +
                                  ") is narrower than the grains' ghost width " + m(e.ghost_width) +
                                  "; use 1 or larger cells (numerics.cell_size)");
    return;
  }
  if (dam_break || coupled) {
    constexpr std::int64_t min_width = 3;
    const std::int64_t nx = std::max<std::int64_t>(1, e.cells[0] / min_width),
                       ny = std::max<std::int64_t>(1, e.cells[1] / min_width);
    if (!fits(nx, ny))
      r.error(grid_field, cut_by + " cannot cut the " + std::to_string(e.cells[0]) + " x " +
                              std::to_string(e.cells[1]) + " cell fluid grid into boxes of at least " +
                              std::to_string(min_width) + " cells: at most " + std::to_string(nx) +
                              " along x and " + std::to_string(ny) + " along y" + grids);
    return;
  }
  const auto fit = [&](double extent) {
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(extent / e.ghost_width)));
  };
  const std::int64_t nx = fit(s.tank.length), ny = fit(s.tank.width);
  if (!fits(nx, ny))
    r.error(grid_field, cut_by + " cannot cut the tank into boxes of at least the ghost width " +
                            m(e.ghost_width) + " (d_max + skin): at most " + std::to_string(nx) +
                            " along x and " + std::to_string(ny) + " along y" + grids);
  else if (e.grains < 1000 * ranks)
    r.warn("numerics.ranks", asked + " ranks for about " + num(static_cast<double>(e.grains)) +
                                 " grains: under 1000 grains a rank, the exchanges cost more than they save");
}

void check_numerics(const JobSpec& s, const SpecEstimate& e, const ValidationLimits& limits, SpecReport& r) {
  if (e.grains > 0) {
    // DEM step against the Rayleigh time: above 20% is risky (LIGGGHTS guidance), above 60% the Hertz
    // contact is no longer resolved (fewer than ~8 steps per collision) and the run cannot be trusted.
    const std::string ratio = percent(e.dem_dt_over_rayleigh);
    const std::string field = s.numerics.dem_dt ? "numerics.dem_dt" : "numerics.dem_dt_rayleigh_fraction";
    if (e.dem_dt_over_rayleigh > 0.6)
      r.error(field, field + ": the DEM step " + num(e.dem_dt) + " s is " + ratio + " of the Rayleigh time " +
                         num(e.rayleigh_time) + " s; at most 60% is allowed (20% recommended)");
    else if (e.dem_dt_over_rayleigh > 0.2)
      r.warn(field, field + ": the DEM step " + num(e.dem_dt) + " s is " + ratio + " of the Rayleigh time " +
                        num(e.rayleigh_time) + " s; above 20% contacts may be under-resolved");
    if (e.grains > limits.max_grains)
      r.error("grains.diameter", "grains.diameter: the column holds about " +
                                     num(static_cast<double>(e.grains)) + " grains, more than the limit of " +
                                     std::to_string(limits.max_grains) +
                                     "; use larger grains, a narrower slab or a smaller column");
  }
  if (e.solves_fluid) {
    const double h = s.numerics.cell_size;
    if (e.grains > 0 && h < e.d_max)
      r.error("numerics.cell_size", "numerics.cell_size: " + m(h) + " is smaller than the largest grain " +
                                        m(e.d_max) +
                                        "; unresolved CFD-DEM needs cells larger than the grains");
    else if (e.grains > 0 && h < 3.0 * s.grains.diameter)
      r.warn("numerics.cell_size", "numerics.cell_size: " + m(h) + " is " + num(h / s.grains.diameter) +
                                       " d; unresolved CFD-DEM is reliable from about 3 d (the paper's "
                                       "settling case uses 2.5 d)");
    const double shortest = std::min(s.tank.length, s.tank.height);
    if (h > shortest / 4.0)
      r.error("numerics.cell_size", "numerics.cell_size: " + m(h) +
                                        " leaves fewer than 4 cells across the tank (" + m(shortest) +
                                        "); use at most " + m(shortest / 4.0));
    if (e.cell_count > limits.max_cells)
      r.error("numerics.cell_size", "numerics.cell_size: the grid has " +
                                        num(static_cast<double>(e.cell_count)) +
                                        " cells, more than the limit of " + std::to_string(limits.max_cells));
    if (s.numerics.coupling_interval && e.dem_dt > 0.0 && *s.numerics.coupling_interval < e.dem_dt)
      r.error("numerics.coupling_interval",
              "numerics.coupling_interval: " + num(*s.numerics.coupling_interval) +
                  " s is shorter than the DEM step " + num(e.dem_dt) + " s");
  }
  if (e.end_time > limits.max_simulated_time_s)
    r.error(s.numerics.end_time ? "numerics.end_time" : "numerics.end_T",
            std::string(s.numerics.end_time ? "numerics.end_time" : "numerics.end_T") +
                ": the run would simulate " + num(e.end_time) + " s, more than the limit of " +
                num(limits.max_simulated_time_s) + " s");
  check_ranks(s, e, limits, r);
  const std::string step_field = s.numerics.dem_dt ? "numerics.dem_dt" : "numerics.dem_dt_rayleigh_fraction";
  if (e.grains > 0 && e.dem_steps > limits.max_dem_steps)
    r.error(step_field, step_field + ": the run would take " + num(static_cast<double>(e.dem_steps)) +
                            " DEM steps, more than the limit of " +
                            num(static_cast<double>(limits.max_dem_steps)) +
                            "; use a longer step or a shorter run");
  if (e.solves_fluid && e.cfd_steps > limits.max_cfd_steps) {
    const std::string field =
        s.numerics.coupling_interval ? "numerics.coupling_interval" : "numerics.cell_size";
    r.error(field, field + ": the run would take at least " + num(static_cast<double>(e.cfd_steps)) +
                       " CFD steps, more than the limit of " +
                       num(static_cast<double>(limits.max_cfd_steps)) +
                       "; use larger cells, a longer coupling interval or a shorter run");
  }
  if (e.snapshots > limits.max_snapshots)
    r.error("output.snapshot_interval_T",
            "output.snapshot_interval_T: the run would write " + num(static_cast<double>(e.snapshots)) +
                " snapshots, more than the limit of " + num(static_cast<double>(limits.max_snapshots)));
  if (e.series_rows > limits.max_series_rows)
    r.error("output.series_interval_T",
            "output.series_interval_T: the run would write " + num(static_cast<double>(e.series_rows)) +
                " series rows, more than the limit of " + num(static_cast<double>(limits.max_series_rows)));
  if (e.output_bytes > limits.max_output_bytes)
    r.error("output.snapshot_interval_T", "output.snapshot_interval_T: the result file would take about " +
                                              num(e.output_bytes / 1e9) + " GB, more than the limit of " +
                                              num(limits.max_output_bytes / 1e9) +
                                              " GB; write fewer snapshots or run a smaller case");
  if (e.memory_bytes > limits.max_memory_bytes)
    r.error("", "the job would need about " + num(e.memory_bytes / (1024.0 * 1024 * 1024)) +
                    " GiB, more than the limit of " + num(limits.max_memory_bytes / (1024.0 * 1024 * 1024)) +
                    " GiB");
  if (s.output.series_interval_T > s.output.snapshot_interval_T)
    r.warn("output.series_interval_T", "output.series_interval_T: " + num(s.output.series_interval_T) +
                                           " is longer than output.snapshot_interval_T " +
                                           num(s.output.snapshot_interval_T));
}

}  // namespace

SpecReport validate(const JobSpec& s, const ValidationLimits& limits) {
  SpecReport r;
  // Ranges and allowed sets, in case the struct was filled in code rather than parsed.
  for (const auto& p : parameters()) {
    const std::string reason = p.check(p.get(s));
    if (!reason.empty()) r.error(p.path, p.path + ": " + reason);
  }
  if (!r.ok()) return r;  // cross-field rules assume each value is in range

  const SpecEstimate e = estimate(s);
  if (s.scenario.kind == scenario_kind::collapse) check_collapse(s, e, r);
  if (s.scenario.kind == scenario_kind::settling) check_settling(s, e, r);
  if (s.scenario.kind == scenario_kind::dam_break) check_dam_break(s, r);
  check_numerics(s, e, limits, r);
  return r;
}

}  // namespace grainflow::api
