#include "grainflow/solver/run/job_runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>

#include "checkpoint.hpp"
#include "coupled_case.hpp"
#include "dam_break_case.hpp"
#include "dem_case.hpp"
#include "deposit_series.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/build_info.hpp"
#include "grainflow/solver/collapse/diagnostics.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/mapping/solid_fraction_field.hpp"
#include "packing_cache.hpp"
#include "result_provenance.hpp"
#include "scoped_omp_threads.hpp"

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

// Snapshot k: the grains, and the grid fields (`fluid_fields` from the water of a submerged run; otherwise
// the solid fraction of the grains on `grid`), plus the local solid fraction over the packing's phi0, the
// quantity of the paper's Fig. 14 (derived here from solid_fraction, so a resumed run rewrites it bitwise).
void write_snapshot(io::ResultWriter& writer, std::size_t k, double t, double T, const dem::ParticleStore& p,
                    const mapping::UniformGrid& grid, double phi0,
                    const std::vector<io::SnapshotField>* fluid_fields = nullptr) {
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
  std::vector<io::SnapshotField> fields;
  mapping::SolidFractionResult dry_solid;
  if (fluid_fields) {
    fields = *fluid_fields;
  } else {
    dry_solid = mapping::solid_fraction_field({p.x, p.y, p.z, p.radius}, grid);
    const std::vector<std::size_t> dims = {static_cast<std::size_t>(grid.cells[2]),
                                           static_cast<std::size_t>(grid.cells[1]),
                                           static_cast<std::size_t>(grid.cells[0])};
    fields.push_back({"solid_fraction", "1", dims, dry_solid.solid_fraction});
  }
  std::vector<double> over_phi0;
  for (const auto& f : fields) {
    if (f.name != "solid_fraction" || !(phi0 > 0.0)) continue;
    over_phi0.resize(f.values.size());
    for (std::size_t c = 0; c < over_phi0.size(); ++c) over_phi0[c] = f.values[c] / phi0;
    fields.push_back({"solid_fraction_over_phi0", "1", f.dims, over_phi0});
    break;
  }
  writer.write_snapshot(k, t, T, {p.id, position, velocity, p.radius, p.color}, fields);
}

// --- checkpoint hooks (checkpoint.hpp) -------------------------------------------------------------------

SnapshotRecord snapshot_record(double t, double T, const dem::ParticleStore& p,
                               const std::vector<io::SnapshotField>* fluid_fields = nullptr) {
  SnapshotRecord r{t, T, {}, {}};
  if (fluid_fields)
    for (const auto& f : *fluid_fields)
      r.fields.push_back({f.name, f.units, std::vector<std::uint64_t>(f.dims.begin(), f.dims.end()),
                          std::vector<double>(f.values.begin(), f.values.end())});
  r.particles.id = p.id;
  r.particles.x = p.x;
  r.particles.y = p.y;
  r.particles.z = p.z;
  r.particles.vx = p.vx;
  r.particles.vy = p.vy;
  r.particles.vz = p.vz;
  r.particles.radius = p.radius;
  r.particles.color = p.color;
  return r;
}

// What a resumed run starts from: the run section and the engine state of the newest valid checkpoint (and,
// for a submerged run, its "fluid" and "coupling" sections, decoded once the water exists).
struct Resume {
  Checkpoint checkpoint;
  CollapseRunState run;
  dem::EngineState engine;
  std::string what;
};

std::optional<Resume> find_resume(CheckpointStore& store, const CheckpointIdentity& identity,
                                  const RunOptions& options, bool coupled) {
  auto notice = [&options](const std::string& m) {
    if (options.on_notice) options.on_notice(m);
  };
  std::vector<std::string> notes;
  auto c = store.load_newest(identity, notes);
  for (const auto& m : notes) notice(m);
  if (!c) {
    notice("no checkpoint in " + store.dir().string() + ": starting from the beginning");
    return std::nullopt;
  }
  const std::string what = "checkpoint " + std::to_string(c->sequence) + " in " + store.dir().string();
  const std::string* run_bytes = c->section("run");
  const std::string* dem_bytes = c->section("dem");
  if (!run_bytes || !dem_bytes)
    throw dem::StateFormatError(what + " lacks its \"run\" or \"dem\" section (not a collapse run)");
  if (coupled && (!c->section("fluid") || !c->section("coupling")))
    throw CheckpointMismatch(
        what + " lacks the \"fluid\" or \"coupling\" section that a run with water or air continues from");
  if (!coupled && (c->section("fluid") || c->section("coupling")))
    throw CheckpointMismatch(what + " holds the fluid of a run with water or air, but this run is DEM only");
  Resume r{std::move(*c), decode_run_state(*run_bytes, what), dem::decode_engine_state(*dem_bytes, what),
           what};
  for (std::uint64_t k = 0; k < r.run.snapshot_index; ++k) store.read_snapshot(k);  // all there and whole
  notice("resuming from " + what + " at T = " + std::to_string(r.checkpoint.T));
  return r;
}

// Writes the rows and snapshots a resumed run had already written into the new result file.
void replay_output(io::ResultWriter& writer, const CollapseRunState& rows, const CheckpointStore& store,
                   const mapping::UniformGrid& grid) {
  if (rows.profile_bins_written) writer.set_profile_bins(rows.profile_x);
  const std::size_t bins = rows.profile_x.size();
  for (std::size_t i = 0; i < rows.profile_T.size(); ++i) {
    std::vector<double> eta;
    if (!rows.profile_eta.empty())
      eta.assign(rows.profile_eta.begin() + static_cast<std::ptrdiff_t>(i * bins),
                 rows.profile_eta.begin() + static_cast<std::ptrdiff_t>((i + 1) * bins));
    writer.append_profile(rows.profile_T[i], std::span<const double>(rows.profile_h).subspan(i * bins, bins),
                          eta);
  }
  const std::size_t cols = rows.series_names.size();
  for (std::size_t i = 0; cols > 0 && i < rows.series_rows.size() / cols; ++i) {
    std::map<std::string, double> row;
    for (std::size_t c = 0; c < cols; ++c) row[rows.series_names[c]] = rows.series_rows[i * cols + c];
    writer.append_series(row);
  }
  for (std::uint64_t k = 0; k < rows.snapshot_index; ++k) {
    const SnapshotRecord r = store.read_snapshot(k);
    if (r.fields.empty()) {
      write_snapshot(writer, k, r.t, r.T, r.particles, grid, rows.phi0_achieved);
      continue;
    }
    std::vector<io::SnapshotField> fields;
    for (const auto& f : r.fields)
      fields.push_back({f.name, f.units, std::vector<std::size_t>(f.dims.begin(), f.dims.end()), f.values});
    write_snapshot(writer, k, r.t, r.T, r.particles, grid, rows.phi0_achieved, &fields);
  }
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
          {"final_front_deposit_x", final_front_deposit_x},
          {"final_runout_deposit_over_l0", final_runout_deposit_over_l0},
          {"final_runout_deposit_over_h0", final_runout_deposit_over_h0},
          {"final_runout_x99_over_l0", final_runout_x99_over_l0},
          {"final_runout_x999_over_l0", final_runout_x999_over_l0},
          {"T_stop", T_stop < 0.0 ? nlohmann::json() : nlohmann::json(T_stop)},
          {"rest_criterion", rest_criterion},
          {"wall_time_s", wall_time_s},
          {"packing_wall_s", packing_wall_s},
          {"collapse_wall_s", collapse_wall_s},
          {"packing_from_cache", packing_from_cache},
          {"resumed_from_T", resumed_from_T < 0.0 ? nlohmann::json() : nlohmann::json(resumed_from_T)},
          {"checkpoints_written", checkpoints_written},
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
  if (spec.scenario.kind == "settling") return run_settling(spec, options);    // CFD-DEM (coupled_case.hpp)
  if (spec.scenario.kind == "dam_break") return run_dam_break(spec, options);  // fluid only
  const auto start = Clock::now();
  const std::string started_at = utc_now();
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(spec.numerics.threads);
  const ScopedOmpThreads team(threads);  // the fluid's loops of a submerged run too
  RunSummary summary;
  auto cancelled = [&options] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };
  auto report = [&options](const Progress& p) {
    if (options.on_progress) options.on_progress(p);
  };

  // 0. Checkpoints (checkpoint.hpp): continue from the newest valid one when asked to.
  const auto effective_threads =
      static_cast<std::int64_t>(threads > 0 ? threads : solver::build_info().max_threads);
  const CheckpointIdentity identity = checkpoint_identity(api::spec_hash(spec), effective_threads);
  std::optional<CheckpointStore> store;
  std::optional<Resume> resume;
  double checkpoint_interval = 0.0;
  const bool submerged = spec.fluid.depth > 0.0;
  // Water, or air over a dry collapse (fluid.air_in_dry_runs): the CFD-DEM coupling of coupled_case.hpp.
  const bool coupled = submerged || spec.fluid.air_in_dry_runs;
  if (!options.checkpoint_dir.empty()) {
    checkpoint_interval =
        options.checkpoint_interval_s < 0.0 ? default_checkpoint_interval_s() : options.checkpoint_interval_s;
    store.emplace(options.checkpoint_dir);
    if (options.resume) resume = find_resume(*store, identity, options, coupled);
  }

  // 1. The packing, from the cache when an identical one was made before (a resumed run has its grains).
  report(Progress{"packing", 0.0, 0.0, 0.0, seconds_since(start), 0.0, 0.0});
  const dem::PackingConfig packing = packing_config(spec, threads);
  const std::string key = packing_key(spec);
  dem::ParticleStore particles;
  if (resume) {
    particles = resume->engine.particles;
    summary.phi0_achieved = resume->run.phi0_achieved;
    summary.packing_from_cache = resume->run.packing_from_cache;
    summary.packing_wall_s = resume->run.packing_wall_s;
    summary.warnings = resume->run.warnings;
    summary.resumed_from_T = resume->checkpoint.T;
  } else {
    std::optional<CachedPacking> cached;
    if (!options.packing_cache_dir.empty()) cached = load_cached_packing(options.packing_cache_dir, key);
    if (cached) {
      particles = std::move(cached->particles);
      summary.phi0_achieved = cached->phi;
      summary.packing_from_cache = true;
    } else {
      dem::PackingConfig watched = packing;
      auto last_packing_report = Clock::now();
      watched.should_stop = [&](std::uint64_t) {
        if (seconds_since(last_packing_report) >= options.progress_interval_s) {
          last_packing_report = Clock::now();
          report(Progress{"packing", 0.0, 0.0, 0.0, seconds_since(start), 0.0, 0.0});
        }
        return cancelled();
      };
      dem::PackingResult packed = dem::pack_column(watched);
      if (packed.cancelled) {  // nothing to keep: no packing is cached and no result is written
        summary.status = "cancelled";
        summary.wall_time_s = seconds_since(start);
        summary.packing_wall_s = summary.wall_time_s;
        summary.warnings.push_back("cancelled while packing: no result file was written");
        return summary;
      }
      if (!packed.settled)
        summary.warnings.push_back("the packing did not settle fully (kinetic energy ratio " +
                                   std::to_string(packed.final_kinetic_ratio) + ", fastest grain " +
                                   std::to_string(packed.max_speed) + " m/s)");
      // The collapse always starts from the packing as the cache holds it (positions, radii, ids, strips; at
      // rest, no contact history), so a run from a fresh packing and one from the cache are bitwise
      // identical.
      const auto cache_dir = options.packing_cache_dir.empty()
                                 ? std::filesystem::path(options.output).parent_path() / ".packing-tmp"
                                 : options.packing_cache_dir;
      store_cached_packing(cache_dir, key, packed, spec.grains.density);
      auto reloaded = load_cached_packing(cache_dir, key);
      if (!reloaded)
        throw std::runtime_error("cannot read back the packing written to " + cache_dir.string());
      if (options.packing_cache_dir.empty()) std::filesystem::remove_all(cache_dir);
      particles = std::move(reloaded->particles);
      summary.phi0_achieved = packed.phi;
    }
    summary.packing_wall_s = seconds_since(start);
    if (std::abs(summary.phi0_achieved - spec.column.phi0) > 0.01)
      summary.warnings.push_back("the packing reached phi0 = " + std::to_string(summary.phi0_achieved) +
                                 ", more than 0.01 from column.phi0 = " + std::to_string(spec.column.phi0));
  }
  summary.grains = static_cast<std::int64_t>(particles.size());

  // 2. The collapse.
  dem::Engine engine(collapse_config(spec, packing, threads), dem::packing_materials(packing, false),
                     std::move(particles));
  if (resume) {
    try {
      engine.restore_state(resume->engine);
    } catch (const std::invalid_argument& e) {
      throw CheckpointMismatch(std::string("the checkpoint does not fit this run: ") + e.what());
    }
  } else {
    engine.set_time(0.0);
    for (const auto& w : engine.warnings()) summary.warnings.push_back(w);
  }
  // Coupled: still water over the tank (or only air, depth 0), coupled to the grains (coupled_case.hpp).
  std::optional<SubmergedTank> water;
  if (coupled) {
    water.emplace(spec, engine);
    if (resume) {
      // The tank's constructor mapped the grains into still water and set their held fluid forces: put the
      // engine back as it was checkpointed, then the water and the coupling.
      try {
        engine.restore_state(resume->engine);
        water->restore_sections(*resume->checkpoint.section("fluid"), *resume->checkpoint.section("coupling"),
                                resume->what);
      } catch (const std::invalid_argument& e) {
        throw CheckpointMismatch(std::string("the checkpoint does not fit this run: ") + e.what());
      }
    } else {
      for (const auto& w : water->warnings()) summary.warnings.push_back(w);
    }
  }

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

  // The CFD grid of the tank for the dry runs' solid fraction, cell for cell the fluid grid of a submerged
  // run (tank_fluid_config): cells of about numerics.cell_size tiling each extent exactly, and a periodic
  // slab narrower than two cells one cell across (its y spacing is then the slab width).
  mapping::UniformGrid grid;
  const double extent[3] = {spec.tank.length, spec.tank.width, spec.tank.height};
  for (int a = 0; a < 3; ++a) {
    const double n = extent[a] / spec.numerics.cell_size;
    const bool thin_slab = a == 1 && spec.tank.sides == "periodic" && n < 2.0;
    grid.cells[a] = thin_slab ? 1L : std::max(1L, std::lround(n));
    grid.spacing[a] = extent[a] / static_cast<double>(grid.cells[a]);
  }
  grid.periodic_y = spec.tank.sides == "periodic";

  io::ResultWriter writer(options.output);
  const double grid_origin[3] = {0.0, 0.0, 0.0};
  writer.set_grid(grid_origin, grid.spacing);
  for (const auto& [name, units] : collapse_series) writer.declare_series(name, units);
  DepositSeries deposit(spec, gate_clear_time / time_scale, summary.phi0_achieved);
  for (const auto& [name, units] : DepositSeries::columns()) writer.declare_series(name, units);
  if (submerged) {
    writer.declare_series("water_surface_max", "m");
    writer.declare_series("basal_excess_pore_pressure", "Pa");
  }

  std::size_t snapshot_index = 0;
  double next_series = 0.0, next_snapshot = 0.0;
  double rest_since = -1.0;
  bool rest_armed = false;
  collapse::CollapseMeasures last;
  bool profile_bins_written = false;
  bool stopped_at_rest = false;
  // Checkpoint hook: the rows written so far (kept only when checkpointing) and the loop state.
  CollapseRunState rows;
  bool skip_events = false;  // a resume after a stop mid-iteration: this time's row and snapshot exist
  const double prior_wall_s = resume ? resume->run.wall_s : 0.0;
  if (resume) {
    rows = std::move(resume->run);
    replay_output(writer, rows, *store, grid);
    deposit.replay(rows);
    snapshot_index = rows.snapshot_index;
    next_series = rows.next_series;
    next_snapshot = rows.next_snapshot;
    rest_since = rows.rest_since;
    rest_armed = rows.rest_armed;
    last = rows.last;
    profile_bins_written = rows.profile_bins_written;
    stopped_at_rest = rows.stopped_at_rest;
    skip_events = rows.events_done;
  } else {
    for (const auto& [name, units] : collapse_series) rows.series_names.push_back(name);
    for (const auto& [name, units] : DepositSeries::columns()) rows.series_names.push_back(name);
    if (submerged)
      for (const char* name : {"water_surface_max", "basal_excess_pore_pressure"})
        rows.series_names.push_back(name);
  }
  auto last_checkpoint = Clock::now();
  auto write_checkpoint = [&](bool events_done) {
    rows.next_series = next_series;
    rows.next_snapshot = next_snapshot;
    rows.snapshot_index = snapshot_index;
    rows.rest_since = rest_since;
    rows.rest_armed = rest_armed;
    rows.stopped_at_rest = stopped_at_rest;
    rows.events_done = events_done;
    rows.last = last;
    rows.phi0_achieved = summary.phi0_achieved;
    rows.packing_from_cache = summary.packing_from_cache;
    rows.packing_wall_s = summary.packing_wall_s;
    rows.wall_s = prior_wall_s + seconds_since(start);
    rows.warnings = summary.warnings;
    rows.profile_bins_written = profile_bins_written;
    Checkpoint c;
    c.identity = identity;
    c.t = engine.time();
    c.T = engine.time() / time_scale;
    c.set_section("run", encode_run_state(rows));
    c.set_section("dem", dem::encode_engine_state(engine.capture_state()));
    if (water) {
      c.set_section("fluid", water->fluid_section());
      c.set_section("coupling", water->coupling_section());
    }
    store->write(std::move(c));
    last_checkpoint = Clock::now();
  };
  auto measure = [&]() {
    const double t = engine.time();
    const auto state = grain_state(engine.particles());
    const auto profile = collapse::surface_profile(state, profile_settings);
    last = collapse::measure_collapse(state, profile_settings, profile);
    if (!profile_bins_written) {
      writer.set_profile_bins(profile.x);
      profile_bins_written = true;
      if (store) rows.profile_x = profile.x;
    }
    std::vector<double> eta;
    if (submerged) eta = water->water_surface(profile.x);
    writer.append_profile(t / time_scale, profile.h, eta);
    std::map<std::string, double> row = {{"t", t},
                                         {"T", t / time_scale},
                                         {"front_x", last.front_x},
                                         {"furthest_grain_x", last.furthest_grain_x},
                                         {"runout_over_l0", (last.front_x - l0) / l0},
                                         {"runout_over_h0", (last.front_x - l0) / h0},
                                         {"max_height", last.max_height},
                                         {"phi_mean_over_phi0", last.phi_mean / summary.phi0_achieved},
                                         {"kinetic_energy", last.kinetic_energy},
                                         {"max_speed", last.max_speed},
                                         {"moving_fraction", last.moving_fraction}};
    deposit.measure(state, t / time_scale, last.max_height, row);
    if (submerged) {
      row["water_surface_max"] = eta.empty() ? 0.0 : *std::max_element(eta.begin(), eta.end());
      row["basal_excess_pore_pressure"] = water->basal_excess_pore_pressure();
    }
    writer.append_series(row);
    if (store) {
      rows.profile_T.push_back(t / time_scale);
      rows.profile_h.insert(rows.profile_h.end(), profile.h.begin(), profile.h.end());
      rows.profile_eta.insert(rows.profile_eta.end(), eta.begin(), eta.end());
      for (const auto& name : rows.series_names) rows.series_rows.push_back(row.at(name));
    }
  };

  const auto collapse_start = Clock::now();
  auto last_report = Clock::now();
  std::uint64_t steps_done = 0;
  // Chunks of at most ~2e6 particle-steps keep cancellation and progress well under a second. A submerged run
  // advances a whole output interval at a time instead, in CFD steps of at most ~4e6 particle-steps (about
  // half a second on two cores at the paper's resolution; cancellation is asked before each of them), so that
  // the chunk's end never cuts a CFD step short (coupled_case.hpp).
  const std::uint64_t max_chunk = std::max<std::uint64_t>(1, 2'000'000 / std::max<std::size_t>(n, 1));
  const double max_cfd_step =
      static_cast<double>(std::max<std::uint64_t>(1, 4'000'000 / std::max<std::size_t>(n, 1))) * dt;
  auto report_collapse = [&] {
    if (seconds_since(last_report) < options.progress_interval_s) return;
    last_report = Clock::now();
    const double wall = seconds_since(collapse_start);
    const double fraction = std::min(1.0, engine.time() / end_time);
    report(Progress{"collapse", fraction, engine.time(), engine.time() / time_scale, seconds_since(start),
                    fraction > 0.0 ? wall * (1.0 - fraction) / fraction : 0.0,
                    wall > 0.0 ? static_cast<double>(steps_done) * static_cast<double>(n) / wall : 0.0});
  };
  for (;;) {
    const double t = engine.time();
    if (!skip_events && t >= next_series - 0.5 * dt) {
      measure();
      next_series += series_dt;
      // Rest: armed once the gate is clear and the grains have moved; then the kinetic energy must stay below
      // the threshold for rest_duration.
      if (t > gate_clear_time && last.kinetic_energy > rest_energy) rest_armed = true;
      if (rest_armed && last.kinetic_energy < rest_energy) {
        if (rest_since < 0.0) rest_since = t;
        if (spec.numerics.stop_at_rest && spec.numerics.rest_criterion == "kinetic_energy" &&
            t - rest_since >= rest_duration)
          stopped_at_rest = true;
      } else {
        rest_since = -1.0;
      }
      if (spec.numerics.stop_at_rest && spec.numerics.rest_criterion == "deposit" && deposit.at_rest())
        stopped_at_rest = true;
    }
    if (!skip_events && t >= next_snapshot - 0.5 * dt) {
      if (water) {
        const std::vector<io::SnapshotField> fields = water->snapshot_fields();
        if (store)
          store->write_snapshot(snapshot_index,
                                snapshot_record(t, t / time_scale, engine.particles(), &fields));
        write_snapshot(writer, snapshot_index++, t, t / time_scale, engine.particles(), grid,
                       summary.phi0_achieved, &fields);
      } else {
        if (store)
          store->write_snapshot(snapshot_index, snapshot_record(t, t / time_scale, engine.particles()));
        write_snapshot(writer, snapshot_index++, t, t / time_scale, engine.particles(), grid,
                       summary.phi0_achieved);
      }
      next_snapshot += snapshot_dt;
    }
    skip_events = false;
    if (stopped_at_rest || t >= end_time - 0.5 * dt || cancelled()) break;
    const double next_event = std::min({next_series, next_snapshot, end_time});
    const auto steps_to_event =
        static_cast<std::uint64_t>(std::max(1.0, std::ceil((next_event - t) / dt - 1e-9)));
    if (water) {  // whole CFD steps, each with its DEM sub-steps, landing on the next output time
      std::uint64_t counted = engine.stats().steps;
      auto count_steps = [&] {
        steps_done += engine.stats().steps - counted;
        counted = engine.stats().steps;
      };
      water->advance_to(t + static_cast<double>(steps_to_event) * dt, max_cfd_step, [&] {
        count_steps();
        report_collapse();
        return !cancelled();
      });
      count_steps();
    } else {
      const std::uint64_t chunk = std::min(steps_to_event, max_chunk);
      engine.run(chunk);
      steps_done += chunk;
    }
    report_collapse();
    if (store && seconds_since(last_checkpoint) >= checkpoint_interval) write_checkpoint(false);
  }
  if (store && cancelled()) write_checkpoint(true);  // "checkpoint now" on cancel / SIGTERM
  summary.collapse_wall_s = seconds_since(collapse_start);
  summary.status = cancelled() ? "cancelled" : "succeeded";
  summary.final_t = engine.time();
  summary.final_T = engine.time() / time_scale;
  summary.final_front_x = last.front_x;
  summary.final_runout_over_l0 = (last.front_x - l0) / l0;
  summary.final_runout_over_h0 = (last.front_x - l0) / h0;
  summary.final_max_height = last.max_height;
  if (rest_since >= 0.0) summary.T_at_rest = rest_since / time_scale;
  deposit.fill(summary);
  if (engine.stats().max_overlap_ratio > 0.01)
    summary.warnings.push_back("the largest overlap reached " +
                               std::to_string(100.0 * engine.stats().max_overlap_ratio) +
                               "% of d (more than 1%): stiffen the grains or shorten the time step");

  report(Progress{"writing", 1.0, engine.time(), summary.final_T, seconds_since(start), 0.0, 0.0});
  summary.wall_time_s = prior_wall_s + seconds_since(start);
  if (store) summary.checkpoints_written = store->written();
  write_provenance(writer, spec, summary, threads, started_at);
  writer.set_attribute("gate", std::string("DEM side only (as in the paper)"));
  writer.set_attribute("rest_criterion", summary.rest_criterion);
  if (water) {
    const coupling::CouplingCost& cost = water->coupling().cost();
    writer.set_attribute("coupling",
                         std::string("CFDEM model A: Di Felice drag alpha_f^(2-chi), -V_p grad P"));
    writer.set_attribute("cost_split_s", "dem " + std::to_string(cost.dem_s) + ", void_fraction " +
                                             std::to_string(cost.void_fraction_s) + ", forces " +
                                             std::to_string(cost.forces_s) + ", fluid " +
                                             std::to_string(cost.fluid_s));
  }
  if (summary.resumed_from_T >= 0.0) writer.set_attribute("resumed_from_T", summary.resumed_from_T);
  writer.finish();
  if (store && summary.status == "succeeded") store->remove_all();  // the result replaces them
  return summary;
}

}  // namespace grainflow::run
