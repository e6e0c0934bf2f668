#include "dam_break_case.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "coupled_case.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "result_provenance.hpp"
#include "scoped_omp_threads.hpp"

namespace grainflow::run {

namespace {

using Clock = std::chrono::steady_clock;

// eta of cell column i: sum_k alpha_1 h_z, averaged over the cells across y [m].
double column_water_height(const fluid::FluidSolver& fluid, int i) {
  const fluid::Grid& g = fluid.grid();
  double eta = 0.0;
  for (int j = 0; j < g.n[1]; ++j)
    for (int k = 0; k < g.n[2]; ++k) eta += fluid.alpha1()(i, j, k) * g.h[2];
  return eta / g.n[1];
}

}  // namespace

double water_front_x(const fluid::FluidSolver& fluid) {
  const fluid::Grid& g = fluid.grid();
  const double layer = g.h[2];  // one cell thick
  int last = -1;
  double eta_last = 0.0;
  for (int i = 0; i < g.n[0]; ++i) {
    const double eta = column_water_height(fluid, i);
    if (eta >= layer) {
      last = i;
      eta_last = eta;
    }
  }
  if (last < 0) return 0.0;
  if (last == g.n[0] - 1) return g.face(0, g.n[0]);
  const double eta_next = column_water_height(fluid, last + 1);
  const double s = (eta_last - layer) / std::max(eta_last - eta_next, 1e-300);
  return g.center(0, last) + std::clamp(s, 0.0, 1.0) * g.h[0];
}

double residual_column_height(const fluid::FluidSolver& fluid) {
  return column_water_height(fluid, 0);
}

RunSummary run_dam_break(const api::JobSpec& spec, const RunOptions& options) {
  const auto started = Clock::now();
  const std::string start_time = utc_now();
  const api::SpecEstimate est = api::estimate(spec);
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(spec.numerics.threads);
  const ScopedOmpThreads team(threads);
  auto cancelled = [&options] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };

  const double a = spec.dam_break.width, height = spec.dam_break.height;
  if (a >= spec.tank.length || height >= spec.tank.height)
    throw std::invalid_argument("dam_break.width and dam_break.height: the column (" + std::to_string(a) +
                                " x " + std::to_string(height) + " m) must fit inside the tank (" +
                                std::to_string(spec.tank.length) + " x " + std::to_string(spec.tank.height) +
                                " m)");
  fluid::FluidSolver fluid(tank_fluid_config(spec));
  fluid.set_alpha1_indicator([a, height](double x, double, double z) { return x < a && z < height; });
  fluid.set_hydrostatic_pressure();
  const double volume0 = fluid.water_volume();

  // Martin & Moyce (1952): the front Z = z/a against T = n t sqrt(g/a), n^2 = height/a; the residual height
  // H = eta/height against tau = t sqrt(g/a).
  const double n_mm = std::sqrt(height / a), rate_tau = std::sqrt(api::gravity / a);

  io::ResultWriter writer(options.output);
  for (const auto& [name, units] :
       std::vector<std::pair<std::string, std::string>>{{"t", "s"},
                                                        {"T", "1"},
                                                        {"T_mm", "1"},
                                                        {"tau_mm", "1"},
                                                        {"water_front_x", "m"},
                                                        {"water_front_over_a", "1"},
                                                        {"residual_height_over_height", "1"},
                                                        {"max_speed", "m/s"},
                                                        {"water_volume", "m^3"}})
    writer.declare_series(name, units);
  const fluid::Grid& grid = fluid.grid();
  const double origin[3] = {grid.origin[0], grid.origin[1], grid.origin[2]};
  const double spacing[3] = {grid.h[0], grid.h[1], grid.h[2]};
  writer.set_grid(origin, spacing);

  const std::size_t cells = static_cast<std::size_t>(grid.cells());
  const std::vector<std::size_t> dims{static_cast<std::size_t>(grid.n[2]),
                                      static_cast<std::size_t>(grid.n[1]),
                                      static_cast<std::size_t>(grid.n[0])};
  std::vector<std::size_t> dims3 = dims;
  dims3.push_back(3);
  std::vector<double> water(cells), pressure(cells), velocity(3 * cells);
  const std::vector<std::uint32_t> no_ids;
  const std::vector<double> no_values;
  const std::vector<std::int32_t> no_strips;
  auto write_snapshot = [&](std::size_t k) {
    std::size_t c = 0;
    for (int kk = 0; kk < grid.n[2]; ++kk)
      for (int j = 0; j < grid.n[1]; ++j)
        for (int i = 0; i < grid.n[0]; ++i, ++c) {
          water[c] = fluid.alpha1()(i, j, kk);
          pressure[c] = fluid.dynamic_pressure()(i, j, kk);
          const fluid::Vec3 u = fluid.cell_velocity(i, j, kk);
          for (std::size_t d = 0; d < 3; ++d) velocity[3 * c + d] = u[d];
        }
    writer.write_snapshot(k, fluid.time(), fluid.time() / est.time_scale,
                          {no_ids, no_values, no_values, no_values, no_strips},
                          {{"alpha_water", "1", dims, water},
                           {"velocity", "m/s", dims3, velocity},
                           {"pressure_dynamic", "Pa", dims, pressure}});
  };

  const double series_dt = spec.output.series_interval_T * est.time_scale;
  const double snapshot_dt = spec.output.snapshot_interval_T * est.time_scale;
  double next_series = 0.0, next_snapshot = 0.0, last_progress = -1.0, front = 0.0;
  std::size_t snapshot = 0;
  while (true) {
    const double t = fluid.time();
    if (t >= next_series - 1e-12) {
      front = water_front_x(fluid);
      writer.append_series({{"t", t},
                            {"T", t / est.time_scale},
                            {"T_mm", n_mm * rate_tau * t},
                            {"tau_mm", rate_tau * t},
                            {"water_front_x", front},
                            {"water_front_over_a", front / a},
                            {"residual_height_over_height", residual_column_height(fluid) / height},
                            {"max_speed", fluid.max_speed()},
                            {"water_volume", fluid.water_volume()}});
      next_series += series_dt;
    }
    if (t >= next_snapshot - 1e-12) {
      write_snapshot(snapshot++);
      next_snapshot += snapshot_dt;
    }
    if (t >= est.end_time * (1.0 - 1e-12) || cancelled()) break;
    // The controller's step (outputs are written at the first step past their time, with its real t), the
    // last one shortened to land on the end time.
    fluid.step(std::min(fluid.suggest_time_step().chosen, est.end_time - t));
    const double wall = std::chrono::duration<double>(Clock::now() - started).count();
    if (options.on_progress && wall - last_progress >= options.progress_interval_s) {
      last_progress = wall;
      Progress pr;
      pr.phase = "dam_break";
      pr.fraction = std::min(1.0, fluid.time() / est.end_time);
      pr.t = fluid.time();
      pr.T = fluid.time() / est.time_scale;
      pr.wall_s = wall;
      pr.eta_s = pr.fraction > 0 ? wall * (1.0 - pr.fraction) / pr.fraction : 0.0;
      options.on_progress(pr);
    }
  }
  RunSummary summary;
  summary.status = cancelled() ? "cancelled" : "succeeded";
  summary.final_t = fluid.time();
  summary.final_T = fluid.time() / est.time_scale;
  summary.final_front_x = front;
  summary.wall_time_s = std::chrono::duration<double>(Clock::now() - started).count();
  summary.collapse_wall_s = summary.wall_time_s;
  const double volume_error = fluid.water_volume() / volume0 - 1.0;
  if (std::abs(volume_error) > 1e-6)
    summary.warnings.push_back("the water volume changed by " + std::to_string(volume_error * 100.0) +
                               "% (water left through the open top?)");
  write_provenance(writer, spec, summary, threads, start_time);
  writer.set_attribute("cfd_steps", static_cast<std::int64_t>(fluid.steps()));
  writer.finish();
  return summary;
}

}  // namespace grainflow::run
