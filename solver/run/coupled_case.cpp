#include "coupled_case.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>

#include "dem_case.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/build_info.hpp"
#include "grainflow/solver/coupling/coupling_state.hpp"
#include "grainflow/solver/coupling/di_felice_drag.hpp"
#include "grainflow/solver/dem/binary_io.hpp"
#include "grainflow/solver/fluid/fluid_state.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "result_provenance.hpp"
#include "scoped_omp_threads.hpp"

namespace grainflow::run {

namespace {

using Clock = std::chrono::steady_clock;

int cells_along(double length, double h, const char* field, bool slab) {
  const double n = length / h;
  if (slab && n < 2.0) return 1;  // a thin periodic slab: one cell across
  const long rounded = std::lround(n);
  if (rounded < 1 || std::abs(n - static_cast<double>(rounded)) > 0.01 * n)
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(length) +
                                " m is not a whole number of numerics.cell_size = " + std::to_string(h) +
                                " m cells");
  return static_cast<int>(rounded);
}

}  // namespace

fluid::FluidConfig tank_fluid_config(const api::JobSpec& s) {
  fluid::FluidConfig c;
  const double h = s.numerics.cell_size;
  const bool slab = s.tank.sides == "periodic";
  const int nx = cells_along(s.tank.length, h, "tank.length", false);
  const int ny = cells_along(s.tank.width, h, "tank.width", slab);
  const int nz = cells_along(s.tank.height, h, "tank.height", false);
  c.grid = fluid::Grid::box({nx, ny, nz}, {s.tank.length, s.tank.width, s.tank.height});
  c.bc = fluid::Boundaries::open_tank();  // walls at x and the floor, periodic y, open top
  if (!slab) c.bc.at(1, 0).kind = c.bc.at(1, 1).kind = fluid::BcKind::kWall;
  c.water = {s.fluid.water_density, s.fluid.water_viscosity};
  c.air = {s.fluid.air_density, s.fluid.air_viscosity};
  c.gravity = {0.0, 0.0, -api::gravity};
  c.sigma = s.fluid.surface_tension;
  c.c_alpha = s.fluid.interface_compression;
  c.dt.max_courant = s.numerics.max_courant;
  c.dt.max_alpha_courant = s.numerics.max_courant;
  c.validate();
  return c;
}

void set_still_water(fluid::FluidSolver& fluid, double depth) {
  // alpha_1 = the part of each cell below the surface (exact for a flat surface), hydrostatic pressure.
  const double h = fluid.grid().h[2];
  fluid.set_alpha1(
      [depth, h](double, double, double z) { return std::clamp((depth - (z - 0.5 * h)) / h, 0.0, 1.0); });
  fluid.set_hydrostatic_pressure();
}

coupling::CouplingConfig coupling_config(const api::JobSpec& s) {
  coupling::CouplingConfig c;
  c.alpha_min = s.numerics.min_void_fraction;
  c.drag_model = coupling::drag_model_from_name(s.fluid.drag_model);
  if (s.numerics.coupling_interval) c.coupling_interval = *s.numerics.coupling_interval;
  return c;
}

SubmergedTank::SubmergedTank(const api::JobSpec& spec, dem::Engine& engine)
    : spec_(spec), fluid_(std::make_unique<fluid::FluidSolver>(tank_fluid_config(spec))) {
  set_still_water(*fluid_, spec.fluid.depth);
  coupling_ = std::make_unique<coupling::CfdDemCoupling>(engine, *fluid_, coupling_config(spec));
  const fluid::Grid& g = fluid_->grid();
  for (int i = 0; i < g.n[0] && g.center(0, i) < spec_.column.l0; ++i)
    for (int j = 0; j < g.n[1]; ++j) basal_still_.push_back(fluid_->cell_pressure(i, j, 0));
}

void SubmergedTank::advance_to(double t, double max_cfd_step, const std::function<bool()>& keep_going) {
  coupling_->advance_to(t, max_cfd_step, keep_going);
}

std::vector<double> SubmergedTank::water_surface(std::span<const double> x) const {
  const fluid::Grid& g = fluid_->grid();
  std::vector<double> column(static_cast<std::size_t>(g.n[0]), 0.0);
  for (int i = 0; i < g.n[0]; ++i) {
    double h = 0.0;
    for (int k = 0; k < g.n[2]; ++k) {
      double a = 0.0;
      for (int j = 0; j < g.n[1]; ++j) a += fluid_->alpha1()(i, j, k);
      h += a / g.n[1] * g.h[2];
    }
    column[static_cast<std::size_t>(i)] = h;
  }
  std::vector<double> eta(x.size());
  for (std::size_t b = 0; b < x.size(); ++b) {
    const double s = (x[b] - g.origin[0]) / g.h[0] - 0.5;  // in cell-centre units
    const int i0 = std::clamp(static_cast<int>(std::floor(s)), 0, g.n[0] - 1);
    const int i1 = std::min(i0 + 1, g.n[0] - 1);
    const double f = std::clamp(s - i0, 0.0, 1.0);
    eta[b] = (1.0 - f) * column[static_cast<std::size_t>(i0)] + f * column[static_cast<std::size_t>(i1)];
  }
  return eta;
}

double SubmergedTank::basal_excess_pore_pressure() const {
  const fluid::Grid& g = fluid_->grid();
  double sum = 0.0;
  std::size_t n = 0;
  for (int i = 0; i < g.n[0] && g.center(0, i) < spec_.column.l0; ++i)
    for (int j = 0; j < g.n[1]; ++j, ++n) sum += fluid_->cell_pressure(i, j, 0) - basal_still_[n];
  return n ? sum / static_cast<double>(n) : 0.0;
}

std::string SubmergedTank::fluid_section() const {
  return fluid::encode_fluid_state(fluid_->capture_state());
}

std::string SubmergedTank::coupling_section() const {
  dem::BinaryWriter w;
  w.put_string(coupling::encode_coupling_state(coupling_->capture_state()));
  w.put_vector(basal_still_);
  return std::move(w.bytes());
}

void SubmergedTank::restore_sections(std::string_view fluid, std::string_view coupling,
                                     const std::string& what) {
  const fluid::FluidState f = fluid::decode_fluid_state(fluid, what + " (fluid section)");
  dem::BinaryReader r(coupling, what + " (coupling section)");
  const std::string state = r.get_string("coupling state");
  const coupling::CouplingState c = coupling::decode_coupling_state(state, r.what());
  std::vector<double> basal = r.get_vector<double>("basal still-water pressures", basal_still_.size());
  if (r.remaining() != 0)
    throw dem::StateFormatError(r.what() + ": " + std::to_string(r.remaining()) + " unread bytes");
  fluid_->restore_state(f);
  coupling_->restore_state(c);
  basal_still_ = std::move(basal);
}

std::vector<io::SnapshotField> SubmergedTank::snapshot_fields() {
  const fluid::Grid& g = fluid_->grid();
  const std::size_t n = static_cast<std::size_t>(g.cells());
  solid_.resize(n);
  water_.resize(n);
  pressure_.resize(n);
  velocity_.resize(3 * n);
  std::size_t c = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i, ++c) {
        solid_[c] = 1.0 - coupling_->void_fraction()[c];
        water_[c] = fluid_->alpha1()(i, j, k);
        pressure_[c] = fluid_->dynamic_pressure()(i, j, k);
        const fluid::Vec3 u = fluid_->cell_velocity(i, j, k);
        for (std::size_t d = 0; d < 3; ++d) velocity_[3 * c + d] = u[d];
      }
  const std::vector<std::size_t> dims{static_cast<std::size_t>(g.n[2]), static_cast<std::size_t>(g.n[1]),
                                      static_cast<std::size_t>(g.n[0])};
  std::vector<std::size_t> dims3 = dims;
  dims3.push_back(3);
  return {{"solid_fraction", "1", dims, solid_},
          {"alpha_water", "1", dims, water_},
          {"velocity", "m/s", dims3, velocity_},
          {"pressure_dynamic", "Pa", dims, pressure_}};
}

RunSummary run_settling(const api::JobSpec& spec, const RunOptions& options) {
  const auto started = Clock::now();
  const std::string start_time = utc_now();
  const api::SpecEstimate est = api::estimate(spec);
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(spec.numerics.threads);
  const ScopedOmpThreads team(threads);  // the fluid's loops
  auto cancelled = [&options] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };

  // The grain, released at rest above the middle of the box.
  const double r = 0.5 * spec.grains.diameter;
  const double z0 = spec.fluid.depth + spec.settling.release_height;
  if (z0 + r > spec.tank.height)
    throw std::invalid_argument("settling.release_height: the grain (top at " + std::to_string(z0 + r) +
                                " m) must start inside the tank (tank.height " +
                                std::to_string(spec.tank.height) + " m)");
  dem::ParticleStore grains;
  grains.add(0, {0.5 * spec.tank.length, 0.5 * spec.tank.width, z0}, r, spec.grains.density);
  const dem::Material glass{"grain", spec.grains.density, spec.grains.youngs_modulus,
                            spec.grains.poisson_ratio};
  const dem::Interaction contact = grain_grain_interaction(spec);
  const dem::Interaction wall = grain_wall_interaction(spec);
  dem::EngineConfig ecfg;
  ecfg.dt = dem_time_step(spec);
  ecfg.gravity = {0.0, 0.0, -api::gravity};
  ecfg.skin = spec.numerics.neighbor_skin * spec.grains.diameter;
  ecfg.threads = threads;
  ecfg.tank.length = spec.tank.length;
  ecfg.tank.width = spec.tank.width;
  ecfg.tank.height = spec.tank.height;
  ecfg.tank.periodic_y = spec.tank.sides == "periodic";
  dem::MaterialSet materials = dem::MaterialSet::single(glass, contact, glass, wall);
  materials.normal_model = normal_model(spec);
  materials.characteristic_velocity = spec.grains.characteristic_velocity;
  dem::Engine engine(ecfg, materials, grains);

  fluid::FluidSolver fluid(tank_fluid_config(spec));
  set_still_water(fluid, spec.fluid.depth);
  coupling::CfdDemCoupling coupled(engine, fluid, coupling_config(spec));

  RunSummary summary;
  summary.grains = 1;
  summary.warnings = coupled.warnings();
  for (const auto& w : engine.warnings()) summary.warnings.push_back(w);

  io::ResultWriter writer(options.output);
  for (const auto& [name, units] :
       std::vector<std::pair<std::string, std::string>>{{"t", "s"},
                                                        {"T", "1"},
                                                        {"particle_z", "m"},
                                                        {"particle_vz", "m/s"},
                                                        {"void_fraction_at_grain", "1"}})
    writer.declare_series(name, units);
  const fluid::Grid& grid = fluid.grid();
  const double origin[3] = {grid.origin[0], grid.origin[1], grid.origin[2]};
  const double spacing[3] = {grid.h[0], grid.h[1], grid.h[2]};
  writer.set_grid(origin, spacing);

  auto write_snapshot = [&](std::size_t k) {
    const dem::ParticleStore& p = engine.particles();
    const std::vector<double> pos{p.x[0], p.y[0], p.z[0]}, vel{p.vx[0], p.vy[0], p.vz[0]};
    io::SnapshotParticles sp{p.id, pos, vel, p.radius, p.color};
    const std::size_t n = static_cast<std::size_t>(grid.cells());
    std::vector<double> solid(n), water(n), pressure(n), velocity(3 * n);
    std::size_t c = 0;
    for (int kk = 0; kk < grid.n[2]; ++kk)
      for (int j = 0; j < grid.n[1]; ++j)
        for (int i = 0; i < grid.n[0]; ++i, ++c) {
          solid[c] = 1.0 - coupled.void_fraction()[c];
          water[c] = fluid.alpha1()(i, j, kk);
          pressure[c] = fluid.dynamic_pressure()(i, j, kk);
          const fluid::Vec3 u = fluid.cell_velocity(i, j, kk);
          for (int d = 0; d < 3; ++d)
            velocity[3 * c + static_cast<std::size_t>(d)] = u[static_cast<std::size_t>(d)];
        }
    const std::vector<std::size_t> dims{static_cast<std::size_t>(grid.n[2]),
                                        static_cast<std::size_t>(grid.n[1]),
                                        static_cast<std::size_t>(grid.n[0])};
    std::vector<std::size_t> dims3 = dims;
    dims3.push_back(3);
    writer.write_snapshot(k, coupled.time(), coupled.time() / est.time_scale, sp,
                          {{"solid_fraction", "1", dims, solid},
                           {"alpha_water", "1", dims, water},
                           {"velocity", "m/s", dims3, velocity},
                           {"pressure_dynamic", "Pa", dims, pressure}});
  };

  const double series_dt = spec.output.series_interval_T * est.time_scale;
  const double snapshot_dt = spec.output.snapshot_interval_T * est.time_scale;
  double next_series = 0.0, next_snapshot = 0.0, last_progress = -1.0;
  std::size_t snapshot = 0;
  long steps = 0;
  while (true) {
    const double t = coupled.time();
    if (t >= next_series - 1e-12) {
      const dem::ParticleStore& p = engine.particles();
      writer.append_series({{"t", t},
                            {"T", t / est.time_scale},
                            {"particle_z", p.z[0]},
                            {"particle_vz", p.vz[0]},
                            {"void_fraction_at_grain", coupled.void_fraction_at_grain(0)}});
      next_series += series_dt;
    }
    if (t >= next_snapshot - 1e-12) {
      write_snapshot(snapshot++);
      next_snapshot += snapshot_dt;
    }
    // The grain rests on the floor: nothing more to see.
    const bool on_floor = engine.particles().z[0] < 1.05 * r && std::abs(engine.particles().vz[0]) < 1e-4;
    if (t >= est.end_time || cancelled() || (spec.numerics.stop_at_rest && on_floor)) break;
    coupled.step();
    ++steps;
    const double wall = std::chrono::duration<double>(Clock::now() - started).count();
    if (options.on_progress && wall - last_progress >= options.progress_interval_s) {
      last_progress = wall;
      Progress pr;
      pr.phase = "settling";
      pr.fraction = std::min(1.0, coupled.time() / est.end_time);
      pr.t = coupled.time();
      pr.T = coupled.time() / est.time_scale;
      pr.wall_s = wall;
      pr.eta_s = pr.fraction > 0 ? wall * (1.0 - pr.fraction) / pr.fraction : 0.0;
      pr.particle_steps_per_s = static_cast<double>(engine.stats().steps) / std::max(wall, 1e-9);
      options.on_progress(pr);
    }
  }
  // Terminal velocity of the same grain in unbounded water with the same drag law (alpha_f = 1), by
  // bisection.
  const double d = spec.grains.diameter, V = std::numbers::pi * d * d * d / 6.0;
  const double weight = (spec.grains.density - spec.fluid.water_density) * V * api::gravity;
  double lo = 0.0, hi = 100.0;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    const coupling::DragCoefficient c = coupling::drag_coefficient(
        coupled.config().drag_model, d, spec.fluid.water_density, spec.fluid.water_viscosity, 1.0, v);
    (c.beta * v > weight ? hi : lo) = v;
  }

  summary.status = cancelled() ? "cancelled" : "succeeded";
  summary.final_t = coupled.time();
  summary.final_T = coupled.time() / est.time_scale;
  summary.wall_time_s = std::chrono::duration<double>(Clock::now() - started).count();
  summary.collapse_wall_s = summary.wall_time_s;
  write_provenance(writer, spec, summary, threads, start_time);
  writer.set_attribute("coupling", std::string("CFDEM model A: Di Felice drag alpha_f^(2-chi), -V_p grad P"));
  writer.set_attribute("terminal_velocity_reference", 0.5 * (lo + hi));
  const coupling::CouplingCost& cost = coupled.cost();
  writer.set_attribute("cost_split_s", "dem " + std::to_string(cost.dem_s) + ", void_fraction " +
                                           std::to_string(cost.void_fraction_s) + ", forces " +
                                           std::to_string(cost.forces_s) + ", fluid " +
                                           std::to_string(cost.fluid_s));
  writer.set_attribute("cfd_steps", static_cast<std::int64_t>(steps));
  writer.finish();
  return summary;
}

}  // namespace grainflow::run
