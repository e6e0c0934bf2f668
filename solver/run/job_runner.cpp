#include "grainflow/solver/run/job_runner.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>
#include <stdexcept>

#include "dem_case.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/build_info.hpp"
#include "grainflow/solver/collapse/diagnostics.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/mapping/solid_fraction_field.hpp"
#include "packing_cache.hpp"

namespace grainflow::run {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double gravity = 9.81;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

collapse::GrainState grain_state(const dem::ParticleStore& p) {
  return {p.x, p.y, p.z, p.radius, p.vx, p.vy, p.vz, p.mass, p.wx, p.wy, p.wz};
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buffer;
}

std::string host_name() {
  char buffer[256] = {};
  if (::gethostname(buffer, sizeof buffer - 1) != 0) return "unknown";
  return buffer;
}

// The series of a dry collapse, with their units (api/result_format.md).
const std::vector<std::pair<std::string, std::string>> collapse_series = {
    {"t", "s"},
    {"T", "1"},
    {"front_x", "m"},
    {"furthest_grain_x", "m"},
    {"runout_over_l0", "1"},
    {"runout_over_h0", "1"},
    {"max_height", "m"},
    {"phi_mean_over_phi0", "1"},
    {"kinetic_energy", "J"},
    {"max_speed", "m/s"},
    {"moving_fraction", "1"},
};

void write_snapshot(io::ResultWriter& writer, std::size_t k, double t, double T, const dem::ParticleStore& p,
                    const mapping::UniformGrid& grid) {
  const std::size_t n = p.size();
  std::vector<double> position(3 * n), velocity(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    position[3 * i] = p.x[i];
    position[3 * i + 1] = p.y[i];
    position[3 * i + 2] = p.z[i];
    velocity[3 * i] = p.vx[i];
    velocity[3 * i + 1] = p.vy[i];
    velocity[3 * i + 2] = p.vz[i];
  }
  const auto solid = mapping::solid_fraction_field({p.x, p.y, p.z, p.radius}, grid);
  const std::vector<std::size_t> dims = {static_cast<std::size_t>(grid.cells[2]),
                                         static_cast<std::size_t>(grid.cells[1]),
                                         static_cast<std::size_t>(grid.cells[0])};
  writer.write_snapshot(k, t, T, {p.id, position, velocity, p.radius, p.color},
                        {{"solid_fraction", "1", dims, solid.solid_fraction}});
}

}  // namespace

nlohmann::json Progress::to_json() const {
  return {{"phase", phase},
          {"fraction", fraction},
          {"t", t},
          {"T", T},
          {"wall_s", wall_s},
          {"eta_s", eta_s},
          {"particle_steps_per_s", particle_steps_per_s}};
}

nlohmann::json RunSummary::to_json() const {
  return {{"status", status},
          {"grains", grains},
          {"phi0_achieved", phi0_achieved},
          {"final_t", final_t},
          {"final_T", final_T},
          {"final_front_x", final_front_x},
          {"final_runout_over_l0", final_runout_over_l0},
          {"final_runout_over_h0", final_runout_over_h0},
          {"final_max_height", final_max_height},
          {"T_at_rest", T_at_rest < 0.0 ? nlohmann::json() : nlohmann::json(T_at_rest)},
          {"wall_time_s", wall_time_s},
          {"packing_wall_s", packing_wall_s},
          {"collapse_wall_s", collapse_wall_s},
          {"packing_from_cache", packing_from_cache},
          {"warnings", warnings}};
}

nlohmann::json preflight(const api::JobSpec& spec) {
  const auto e = api::estimate(spec);
  nlohmann::json out = api::to_json(e);
  std::vector<std::string> unsupported;
  try {
    check_supported(spec);
  } catch (const std::invalid_argument& error) {
    unsupported.push_back(error.what());
  }
  out["runnable"] = unsupported.empty();
  out["unsupported"] = unsupported;
  return out;
}

RunSummary run_job(const api::JobSpec& spec, const RunOptions& options) {
  check_supported(spec);
  const auto start = Clock::now();
  const std::string started_at = utc_now();
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(spec.numerics.threads);
  RunSummary summary;
  auto cancelled = [&options] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };
  auto report = [&options](const Progress& p) {
    if (options.on_progress) options.on_progress(p);
  };

  // 1. The packing, from the cache when an identical one was made before.
  report(Progress{"packing", 0.0, 0.0, 0.0, seconds_since(start), 0.0, 0.0});
  const dem::PackingConfig packing = packing_config(spec, threads);
  const std::string key = packing_key(spec);
  dem::ParticleStore particles;
  std::optional<CachedPacking> cached;
  if (!options.packing_cache_dir.empty()) cached = load_cached_packing(options.packing_cache_dir, key);
  if (cached) {
    particles = std::move(cached->particles);
    summary.phi0_achieved = cached->phi;
    summary.packing_from_cache = true;
  } else {
    dem::PackingResult packed = dem::pack_column(packing);
    if (!packed.settled)
      summary.warnings.push_back("the packing did not settle fully (kinetic energy ratio " +
                                 std::to_string(packed.final_kinetic_ratio) + ", fastest grain " +
                                 std::to_string(packed.max_speed) + " m/s)");
    // The collapse always starts from the packing as the cache holds it (positions, radii, ids, strips; at
    // rest, no contact history), so a run from a fresh packing and one from the cache are bitwise identical.
    const auto cache_dir = options.packing_cache_dir.empty()
                               ? std::filesystem::path(options.output).parent_path() / ".packing-tmp"
                               : options.packing_cache_dir;
    store_cached_packing(cache_dir, key, packed, spec.grains.density);
    auto reloaded = load_cached_packing(cache_dir, key);
    if (!reloaded) throw std::runtime_error("cannot read back the packing written to " + cache_dir.string());
    if (options.packing_cache_dir.empty()) std::filesystem::remove_all(cache_dir);
    particles = std::move(reloaded->particles);
    summary.phi0_achieved = packed.phi;
  }
  summary.packing_wall_s = seconds_since(start);
  summary.grains = static_cast<std::int64_t>(particles.size());
  if (std::abs(summary.phi0_achieved - spec.column.phi0) > 0.01)
    summary.warnings.push_back("the packing reached phi0 = " + std::to_string(summary.phi0_achieved) +
                               ", more than 0.01 from column.phi0 = " + std::to_string(spec.column.phi0));

  // 2. The collapse.
  dem::Engine engine(collapse_config(spec, packing, threads), dem::packing_materials(packing, false),
                     std::move(particles));
  engine.set_time(0.0);
  for (const auto& w : engine.warnings()) summary.warnings.push_back(w);

  const double h0 = spec.column.h0, l0 = spec.column.l0;
  const double time_scale = std::sqrt(h0 / gravity);
  const double end_time = spec.numerics.end_time ? *spec.numerics.end_time : spec.numerics.end_T * time_scale;
  const double dt = engine.config().dt;
  const double series_dt = spec.output.series_interval_T * time_scale;
  const double snapshot_dt = spec.output.snapshot_interval_T * time_scale;
  const std::size_t n = engine.particles().size();
  double total_mass = 0.0;
  for (double m : engine.particles().mass) total_mass += m;
  const double rest_energy = spec.numerics.rest_kinetic_energy * total_mass * gravity * h0;
  const double rest_duration = spec.numerics.rest_duration_T * time_scale;
  const double gate_clear_time = spec.gate.release == "instantaneous" ? 0.0 : h0 / spec.gate.speed;

  collapse::ProfileSettings profile_settings;
  profile_settings.tank_length = spec.tank.length;
  profile_settings.slab_width = spec.tank.width;
  profile_settings.grain_diameter = spec.grains.diameter;
  profile_settings.phi0 = summary.phi0_achieved;

  mapping::UniformGrid grid;
  grid.cell_size = spec.numerics.cell_size;
  grid.cells[0] = std::max(1L, std::lround(spec.tank.length / grid.cell_size));
  grid.cells[1] = std::max(1L, std::lround(spec.tank.width / grid.cell_size));
  grid.cells[2] = std::max(1L, std::lround(spec.tank.height / grid.cell_size));
  grid.periodic_y = true;
  grid.cell_size = spec.tank.length / static_cast<double>(grid.cells[0]);  // cubic cells tiling x exactly

  io::ResultWriter writer(options.output);
  const double grid_origin[3] = {0.0, 0.0, 0.0};
  writer.set_grid(grid_origin, grid.cell_size);
  for (const auto& [name, units] : collapse_series) writer.declare_series(name, units);

  std::size_t snapshot_index = 0;
  double next_series = 0.0, next_snapshot = 0.0;
  double rest_since = -1.0;
  bool rest_armed = false;
  collapse::CollapseMeasures last;
  bool profile_bins_written = false;
  auto measure = [&]() {
    const double t = engine.time();
    const auto state = grain_state(engine.particles());
    const auto profile = collapse::surface_profile(state, profile_settings);
    last = collapse::measure_collapse(state, profile_settings, profile);
    if (!profile_bins_written) {
      writer.set_profile_bins(profile.x);
      profile_bins_written = true;
    }
    writer.append_profile(t / time_scale, profile.h);
    writer.append_series({{"t", t},
                          {"T", t / time_scale},
                          {"front_x", last.front_x},
                          {"furthest_grain_x", last.furthest_grain_x},
                          {"runout_over_l0", (last.front_x - l0) / l0},
                          {"runout_over_h0", (last.front_x - l0) / h0},
                          {"max_height", last.max_height},
                          {"phi_mean_over_phi0", last.phi_mean / summary.phi0_achieved},
                          {"kinetic_energy", last.kinetic_energy},
                          {"max_speed", last.max_speed},
                          {"moving_fraction", last.moving_fraction}});
  };

  const auto collapse_start = Clock::now();
  auto last_report = Clock::now();
  std::uint64_t steps_done = 0;
  // Chunks of at most ~2e6 particle-steps keep cancellation and progress well under a second.
  const std::uint64_t max_chunk = std::max<std::uint64_t>(1, 2'000'000 / std::max<std::size_t>(n, 1));
  bool stopped_at_rest = false;
  for (;;) {
    const double t = engine.time();
    if (t >= next_series - 0.5 * dt) {
      measure();
      next_series += series_dt;
      // Rest: armed once the gate is clear and the grains have moved; then the kinetic energy must stay below
      // the threshold for rest_duration.
      if (t > gate_clear_time && last.kinetic_energy > rest_energy) rest_armed = true;
      if (rest_armed && last.kinetic_energy < rest_energy) {
        if (rest_since < 0.0) rest_since = t;
        if (spec.numerics.stop_at_rest && t - rest_since >= rest_duration) stopped_at_rest = true;
      } else {
        rest_since = -1.0;
      }
    }
    if (t >= next_snapshot - 0.5 * dt) {
      write_snapshot(writer, snapshot_index++, t, t / time_scale, engine.particles(), grid);
      next_snapshot += snapshot_dt;
    }
    if (stopped_at_rest || t >= end_time - 0.5 * dt || cancelled()) break;
    const double next_event = std::min({next_series, next_snapshot, end_time});
    const auto steps_to_event =
        static_cast<std::uint64_t>(std::max(1.0, std::ceil((next_event - t) / dt - 1e-9)));
    const std::uint64_t chunk = std::min(steps_to_event, max_chunk);
    engine.run(chunk);
    steps_done += chunk;
    if (seconds_since(last_report) >= options.progress_interval_s) {
      last_report = Clock::now();
      const double wall = seconds_since(collapse_start);
      const double fraction = std::min(1.0, engine.time() / end_time);
      report(Progress{"collapse", fraction, engine.time(), engine.time() / time_scale, seconds_since(start),
                      fraction > 0.0 ? wall * (1.0 - fraction) / fraction : 0.0,
                      wall > 0.0 ? static_cast<double>(steps_done) * static_cast<double>(n) / wall : 0.0});
    }
  }
  summary.collapse_wall_s = seconds_since(collapse_start);
  summary.status = cancelled() ? "cancelled" : "succeeded";
  summary.final_t = engine.time();
  summary.final_T = engine.time() / time_scale;
  summary.final_front_x = last.front_x;
  summary.final_runout_over_l0 = (last.front_x - l0) / l0;
  summary.final_runout_over_h0 = (last.front_x - l0) / h0;
  summary.final_max_height = last.max_height;
  if (rest_since >= 0.0) summary.T_at_rest = rest_since / time_scale;
  if (engine.stats().max_overlap_ratio > 0.01)
    summary.warnings.push_back("the largest overlap reached " +
                               std::to_string(100.0 * engine.stats().max_overlap_ratio) +
                               "% of d (more than 1%): stiffen the grains or shorten the time step");

  report(Progress{"writing", 1.0, engine.time(), summary.final_T, seconds_since(start), 0.0, 0.0});
  summary.wall_time_s = seconds_since(start);
  const auto info = solver::build_info();
  writer.set_attribute("spec", api::to_json(spec).dump());
  writer.set_attribute("spec_hash", api::spec_hash(spec));
  writer.set_attribute("grainflow_version", info.version);
  writer.set_attribute("threads", static_cast<std::int64_t>(threads > 0 ? threads : info.max_threads));
  writer.set_attribute("wall_time_s", summary.wall_time_s);
  writer.set_attribute("status", summary.status);
  writer.set_attribute("summary", summary.to_json().dump());
  writer.set_attribute("host", host_name());
  writer.set_attribute("build_flags", info.compiler + " " + info.build_type + " " + info.flags);
  writer.set_attribute("start_time", started_at);
  writer.set_attribute("gate", std::string("DEM side only (as in the paper)"));
  writer.finish();
  return summary;
}

}  // namespace grainflow::run
