// The collapse scenario of the run loop (run_loop.hpp): the column packed (or loaded from the packing cache,
// or from the checkpoint), released by the gate, measured at every series time (collapse series, deposit
// fronts and rest criterion, surface profiles), dry or with the water and air of coupled_case.hpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>
#include <stdexcept>

#include "coupled_case.hpp"
#include "dem_case.hpp"
#include "deposit_series.hpp"
#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/collapse/diagnostics.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/mapping/solid_fraction_field.hpp"
#include "grainflow/solver/run/collapse_dem.hpp"
#include "packing_cache.hpp"
#include "packing_progress.hpp"
#include "run_loop.hpp"

namespace grainflow::run {
namespace {

constexpr double gravity = physical_constants::gravity;

// The series of a dry collapse, with their units (api/result_format.md).
const SeriesColumns collapse_series = {
    {"t", "s"},
    {"T", "1"},
    {"front_x", "m"},
    {"furthest_grain_x", "m"},
    {"runout_over_l0", "1"},
    {"runout_over_h0", "1"},
    {"max_height", "m"},
    {"phi_mean_over_phi0", "1"},
    {"phi_mean", "1"},
    {"kinetic_energy", "J"},
    {"potential_energy", "J"},
    {"momentum_x", "kg m/s"},
    {"momentum_y", "kg m/s"},
    {"momentum_z", "kg m/s"},
    {"max_speed", "m/s"},
    {"moving_fraction", "1"},
};
const SeriesColumns submerged_series = {{"water_surface_max", "m"},
                                        {"basal_excess_pore_pressure", "Pa"},
                                        {"basal_excess_pore_pressure_front", "Pa"}};

// The CFD grid of the tank for the dry runs' solid fraction, cell for cell the fluid grid of a submerged
// run (tank_fluid_config): cells of about numerics.cell_size tiling each extent exactly, and a periodic
// slab narrower than two cells one cell across (its y spacing is then the slab width).
mapping::UniformGrid tank_grid(const api::JobSpec& spec) {
  mapping::UniformGrid grid;
  const bool periodic = spec.tank.sides == api::tank_sides::periodic;
  const double extent[3] = {spec.tank.length, spec.tank.width, spec.tank.height};
  for (int a = 0; a < 3; ++a) {
    const double n = extent[a] / spec.numerics.cell_size;
    const bool thin_slab = a == 1 && periodic && n < 2.0;
    grid.cells[a] = thin_slab ? 1L : std::max(1L, std::lround(n));
    grid.spacing[a] = extent[a] / static_cast<double>(grid.cells[a]);
  }
  grid.periodic_y = periodic;
  return grid;
}

const char* packing_stage_name(dem::PackingCheckpoint::Stage stage) {
  using Stage = dem::PackingCheckpoint::Stage;
  switch (stage) {
    case Stage::fill:
      return "fill";
    case Stage::restore:
      return "restore";
    case Stage::restore_after_stop:
      return "restore after every grain was stopped";
    case Stage::quench:
      return "quench";
    case Stage::restore_after_quench:
      return "restore after the quench";
  }
  return "unknown stage";
}

// A fresh packing (the collapse always starts from the packing as the cache holds it: positions, radii, ids,
// strips; at rest, no contact history; so a run from a fresh packing and one from the cache are bitwise
// identical). nullopt: cancelled while packing.
std::optional<dem::ParticleStore> pack_fresh(const ScenarioSetup& setup, const dem::PackingConfig& packing,
                                             RunSummary& summary) {
  const RunOptions& options = setup.options;
  dem::PackingConfig watched = packing;
  watched.make_dem = options.packing_dem;
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start, last_checkpoint = start;
  const std::string key = packing_key(setup.spec, options.packing_dem ? options.packing_ranks : 1);
  auto notice = [&](const std::string& m) {
    if (options.on_notice) options.on_notice(m);
  };
  PackingProgressEstimate estimate;
  std::uint64_t steps0 = 0;  // the steps of the checkpoint this packing continues from
  if (!options.packing_cache_dir.empty()) {
    std::string why;
    if (auto c = load_packing_checkpoint(options.packing_cache_dir, key, why)) {
      steps0 = c->total_steps;
      notice("the packing continues from its checkpoint at step " + std::to_string(steps0) + " (" +
             packing_stage_name(c->stage) + ")");
      watched.resume_from = std::make_shared<const dem::PackingCheckpoint>(std::move(*c));
    } else if (!why.empty()) {
      notice("the packing checkpoint was not used (" + why + "): packing from the start");
    }
    const double interval =
        options.packing_checkpoint_interval_s < 0.0 ? 600.0 : options.packing_checkpoint_interval_s;
    watched.checkpoint_due = [&, interval](const dem::PackingProgress&,
                                           dem::PackingConfig::CheckpointMoment m) {
      const auto now = std::chrono::steady_clock::now();
      const auto since = [&](auto t) { return std::chrono::duration<double>(now - t).count(); };
      return m == dem::PackingConfig::CheckpointMoment::check ? since(last_checkpoint) >= interval
                                                              : since(start) >= interval;
    };
    watched.save_checkpoint = [&](const dem::PackingCheckpoint& c) {
      store_packing_checkpoint(options.packing_cache_dir, key, c);
      last_checkpoint = std::chrono::steady_clock::now();
    };
  }
  estimate.resumed_at(steps0);
  watched.should_stop = [&](const dem::PackingProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const double packing_s = std::chrono::duration<double>(now - start).count();
    estimate.update(p, packing_s);
    if (std::chrono::duration<double>(now - last_report).count() >= options.progress_interval_s) {
      last_report = now;
      // The packing's rate so far: every placed grain moves in every step of the fill and the restore.
      const double rate =
          packing_s > 0.0 ? static_cast<double>(p.grains) * static_cast<double>(p.steps - steps0) / packing_s
                          : 0.0;
      Progress report{
          "packing", estimate.fraction(), 0.0, 0.0, setup.wall_s(), estimate.eta_s(), rate, nullptr, nullptr};
      report.packing = estimate.to_json();
      setup.report(report);
    }
    return setup.cancelled();
  };
  // Moved in, so that the checkpoint continued from is freed once the DEM holds its state.
  dem::PackingResult packed = dem::pack_column(std::move(watched));
  if (packed.cancelled) return std::nullopt;
  if (!packed.settled)
    summary.warnings.push_back("the packing did not settle fully (kinetic energy ratio " +
                               std::to_string(packed.final_kinetic_ratio) + ", fastest grain " +
                               std::to_string(packed.max_speed) + " m/s, " +
                               std::to_string(packed.fast_grains) + " grains at " +
                               std::to_string(packing.speed_tolerance) + " m/s or faster)");
  const auto cache_dir = options.packing_cache_dir.empty()
                             ? std::filesystem::path(options.output).parent_path() / ".packing-tmp"
                             : options.packing_cache_dir;
  store_cached_packing(cache_dir, key, packed, setup.spec.grains.density);
  auto reloaded = load_cached_packing(cache_dir, key);
  if (!reloaded) throw std::runtime_error("cannot read back the packing written to " + cache_dir.string());
  if (options.packing_cache_dir.empty()) {
    std::filesystem::remove_all(cache_dir);
  } else {
    std::error_code ec;  // the packing is stored: its checkpoint has served
    std::filesystem::remove(packing_checkpoint_path(cache_dir, key), ec);
  }
  summary.phi0_achieved = packed.phi;
  summary.phi0_spread = packed.phi_spread;
  summary.phi0_min = packed.phi_min;
  summary.phi0_max = packed.phi_max;
  return std::move(reloaded->particles);
}

// The grains of a fresh start: the cached packing or a new one. nullopt: cancelled while packing. A run that
// packs on ranks takes the one-process packing when the cache holds it, else the one of its rank count.
std::optional<dem::ParticleStore> packed_grains(const ScenarioSetup& setup, const dem::PackingConfig& packing,
                                                RunSummary& summary) {
  std::optional<dem::ParticleStore> grains;
  std::optional<CachedPacking> cached;
  const RunOptions& options = setup.options;
  if (!options.packing_cache_dir.empty()) {
    cached = load_cached_packing(options.packing_cache_dir, packing_key(setup.spec));
    if (!cached && options.packing_dem && options.packing_ranks > 1)
      cached = load_cached_packing(options.packing_cache_dir, packing_key(setup.spec, options.packing_ranks));
  }
  if (cached) {
    grains = std::move(cached->particles);
    summary.phi0_achieved = cached->phi;
    summary.phi0_spread = cached->phi_spread;
    summary.phi0_min = cached->phi_min;
    summary.phi0_max = cached->phi_max;
    summary.packing_from_cache = true;
  } else {
    grains = pack_fresh(setup, packing, summary);
    if (!grains) return std::nullopt;
  }
  summary.packing_wall_s = setup.wall_s();
  summary.fill_friction = packing.fill_friction;
  summary.fill_rolling_friction = packing.fill_rolling_friction;
  if (std::abs(summary.phi0_achieved - setup.spec.column.phi0) > 0.01) {
    const dem::PhiRange reach = dem::reachable_phi_range();
    summary.warnings.push_back(
        "the packing reached phi0 = " + std::to_string(summary.phi0_achieved) +
        ", more than 0.01 from column.phi0 = " + std::to_string(setup.spec.column.phi0) + " (fill friction " +
        std::to_string(packing.fill_friction) + ", rolling " + std::to_string(packing.fill_rolling_friction) +
        "; the calibrated fill reaches " + std::to_string(reach.min) + " to " + std::to_string(reach.max) +
        " with equal grains in a periodic slab, docs/dem.md \"Packing\")");
  }
  return grains;
}

class CollapseScenario final : public Scenario {
 public:
  CollapseScenario(const ScenarioSetup& setup, dem::ParticleStore grains, const dem::EngineState* resumed,
                   RunSummary& summary);

  const char* phase() const override { return "collapse"; }
  double time() const override { return dem_->time(); }
  double time_scale() const override { return time_scale_; }
  double end_time() const override { return end_time_; }
  double time_tolerance() const override { return 0.5 * dt_; }
  std::uint64_t particle_steps() const override { return dem_->steps() * n_; }
  nlohmann::json ranks_progress() const override;
  SeriesColumns series_columns() const override;
  void configure(io::ResultWriter& writer) override;
  void replay(io::ResultWriter& writer, const RunState& state) override;
  SeriesRow measure(io::ResultWriter& writer, RunState& state, bool keep_rows) override;
  SnapshotRecord snapshot() override;
  void write_snapshot(io::ResultWriter& writer, std::size_t k, const SnapshotRecord& record) override;
  bool at_rest(const RunState& state) const override { return state.stopped_at_rest; }
  void advance(double next_output, const std::function<bool()>& keep_going) override;
  void save(Checkpoint& checkpoint) const override;
  void finish(RunSummary& summary, const RunState& state) override;
  void write_attributes(io::ResultWriter& writer, const RunState& state) const override;

 private:
  void restore_water(const ScenarioSetup& setup, const dem::EngineState& resumed);
  void update_rest(double t, RunState& state) const;

  const api::JobSpec& spec_;
  std::unique_ptr<CollapseDem> dem_;    // one process's engine, or the grains on MPI ranks
  std::optional<SubmergedTank> water_;  // still water over the tank (or only air, depth 0)
  const bool submerged_;
  const std::size_t n_;
  const double h0_, l0_, time_scale_, end_time_;
  double dt_ = 0.0;
  const double phi0_;
  double rest_energy_ = 0.0, rest_duration_ = 0.0, gate_clear_time_ = 0.0;
  collapse::ProfileSettings profile_settings_;
  const mapping::UniformGrid grid_;
  std::optional<DepositSeries> deposit_;
  // Chunks of at most ~2e6 particle-steps keep cancellation and progress well under a second. A submerged
  // run advances a whole output interval at a time instead, in CFD steps of at most ~4e6 particle-steps
  // (about half a second on two cores at the paper's resolution; cancellation is asked before each of
  // them), so that the chunk's end never cuts a CFD step short (coupled_case.hpp).
  std::uint64_t max_chunk_ = 1;
  double max_cfd_step_ = 0.0;
};

CollapseScenario::CollapseScenario(const ScenarioSetup& setup, dem::ParticleStore grains,
                                   const dem::EngineState* resumed, RunSummary& summary)
    : spec_(setup.spec),
      submerged_(spec_.fluid.depth > 0.0),
      n_(resumed ? resumed->particles.size() : grains.size()),
      h0_(spec_.column.h0),
      l0_(spec_.column.l0),
      time_scale_(std::sqrt(h0_ / gravity)),
      end_time_(spec_.numerics.end_time ? *spec_.numerics.end_time : spec_.numerics.end_T * time_scale_),
      phi0_(summary.phi0_achieved),
      grid_(tank_grid(spec_)) {
  // The grains' mass: summed in the one-process engine's order (its slots, after its first reorder) where
  // there is one, else in the order they came in.
  const auto mass_of = [](const dem::ParticleStore& p) {
    double sum = 0.0;
    for (double m : p.mass) sum += m;
    return sum;
  };
  double total_mass = mass_of(resumed ? resumed->particles : grains);
  const CollapseDemSetup dem_setup = collapse_dem_setup(spec_, setup.threads);
  const MakeCollapseDem& make = setup.options.collapse_dem ? setup.options.collapse_dem : one_process_dem;
  dem_ = make(dem_setup.config, dem_setup.materials, std::move(grains), resumed);
  dt_ = dem_->dt();
  if (!resumed)
    for (const auto& w : dem_->warnings()) summary.warnings.push_back(w);
  // Water, or air over a dry collapse (fluid.air_in_dry_runs): the CFD-DEM coupling of coupled_case.hpp.
  if (submerged_ || spec_.fluid.air_in_dry_runs) {
    if (CoupledOnRanks* ranks = dem_->coupled()) {
      // The grains and the fluid on ranks: rank 0 keeps the whole grid's fluid.
      water_.emplace(spec_, *ranks, dem_->particles(), dt_, resumed != nullptr);
    } else {
      if (!dem_->engine())
        throw std::invalid_argument(
            "a collapse with water or air (fluid.depth > 0 or fluid.air_in_dry_runs) on ranks needs its "
            "fluid on the same ranks, which this DEM does not have: numerics.ranks must be 1");
      water_.emplace(spec_, *dem_->engine());
    }
    if (resumed)
      restore_water(setup, *resumed);
    else
      for (const auto& w : water_->warnings()) summary.warnings.push_back(w);
  }
  if (dem_->engine()) total_mass = mass_of(dem_->engine()->particles());
  rest_energy_ = spec_.numerics.rest_kinetic_energy * total_mass * gravity * h0_;
  rest_duration_ = spec_.numerics.rest_duration_T * time_scale_;
  gate_clear_time_ = spec_.gate.release == api::gate_release::instantaneous ? 0.0 : h0_ / spec_.gate.speed;
  profile_settings_.tank_length = spec_.tank.length;
  profile_settings_.slab_width = spec_.tank.width;
  profile_settings_.grain_diameter = spec_.grains.diameter;
  profile_settings_.phi0 = phi0_;
  deposit_.emplace(spec_, gate_clear_time_ / time_scale_, phi0_);
  max_chunk_ = std::max<std::uint64_t>(1, 2'000'000 / std::max<std::size_t>(n_, 1));
  max_cfd_step_ =
      static_cast<double>(std::max<std::uint64_t>(1, 4'000'000 / std::max<std::size_t>(n_, 1))) * dt_;
}

// The tank's constructor mapped the grains into still water and set their held fluid forces: put the engine
// back as it was checkpointed, then the water and the coupling.
void CollapseScenario::restore_water(const ScenarioSetup& setup, const dem::EngineState& resumed) {
  restore_or_mismatch([&] {
    if (dem::Engine* engine = dem_->engine()) engine->restore_state(resumed);  // on ranks: built from it
    water_->restore_sections(*setup.resume->section("fluid"), *setup.resume->section("coupling"), setup.what);
  });
}

SeriesColumns CollapseScenario::series_columns() const {
  SeriesColumns columns = collapse_series;
  columns.insert(columns.end(), DepositSeries::columns().begin(), DepositSeries::columns().end());
  if (submerged_) columns.insert(columns.end(), submerged_series.begin(), submerged_series.end());
  return columns;
}

void CollapseScenario::configure(io::ResultWriter& writer) {
  const double grid_origin[3] = {0.0, 0.0, 0.0};
  writer.set_grid(grid_origin, grid_.spacing);
}

void CollapseScenario::replay(io::ResultWriter& writer, const RunState& state) {
  if (state.profile_bins_written) writer.set_profile_bins(state.profile_x);
  const std::size_t bins = state.profile_x.size();
  for (std::size_t i = 0; i < state.profile_T.size(); ++i) {
    std::vector<double> eta;
    if (!state.profile_eta.empty())
      eta.assign(state.profile_eta.begin() + static_cast<std::ptrdiff_t>(i * bins),
                 state.profile_eta.begin() + static_cast<std::ptrdiff_t>((i + 1) * bins));
    writer.append_profile(state.profile_T[i],
                          std::span<const double>(state.profile_h).subspan(i * bins, bins), eta);
  }
  deposit_->replay(state);
}

SeriesRow CollapseScenario::measure(io::ResultWriter& writer, RunState& state, bool keep_rows) {
  const double t = dem_->time(), T = t / time_scale_;
  const collapse::GrainSeries measured = dem_->measure_grains(profile_settings_);
  const collapse::SurfaceProfile& profile = measured.profile;
  const collapse::CollapseMeasures& last = state.last = measured.collapse;
  if (!state.profile_bins_written) {
    writer.set_profile_bins(profile.x);
    state.profile_bins_written = true;
    if (keep_rows) state.profile_x = profile.x;
  }
  std::vector<double> eta;
  if (submerged_) eta = water_->water_surface(profile.x);
  writer.append_profile(T, profile.h, eta);
  SeriesRow row = {{"t", t},
                   {"T", T},
                   {"front_x", last.front_x},
                   {"furthest_grain_x", last.furthest_grain_x},
                   {"runout_over_l0", (last.front_x - l0_) / l0_},
                   {"runout_over_h0", (last.front_x - l0_) / h0_},
                   {"max_height", last.max_height},
                   {"phi_mean_over_phi0", last.phi_mean / phi0_},
                   {"phi_mean", last.phi_mean},
                   {"kinetic_energy", last.kinetic_energy},
                   {"potential_energy", last.potential_energy},
                   {"momentum_x", last.momentum[0]},
                   {"momentum_y", last.momentum[1]},
                   {"momentum_z", last.momentum[2]},
                   {"max_speed", last.max_speed},
                   {"moving_fraction", last.moving_fraction}};
  deposit_->measure(measured.deposit, measured.bulk_speed, T, last.max_height, row);
  if (submerged_) {
    row["water_surface_max"] = eta.empty() ? 0.0 : *std::max_element(eta.begin(), eta.end());
    row["basal_excess_pore_pressure"] = water_->basal_excess_pore_pressure();
    // Under the front: the floor cells in the last quarter column length behind the threshold front (at
    // least one cell), the flowing head (Rondon et al. 2011 measured under the column only).
    const double window = std::max(0.25 * l0_, spec_.numerics.cell_size);
    const double front = std::max(last.front_x, l0_);
    row["basal_excess_pore_pressure_front"] = water_->basal_excess_pore_pressure(front - window, front);
  }
  if (keep_rows) {
    state.profile_T.push_back(T);
    state.profile_h.insert(state.profile_h.end(), profile.h.begin(), profile.h.end());
    state.profile_eta.insert(state.profile_eta.end(), eta.begin(), eta.end());
  }
  update_rest(t, state);
  return row;
}

// Rest: armed once the gate is clear and the grains have moved; then the kinetic energy must stay below the
// threshold for rest_duration (numerics.rest_criterion kinetic_energy), or the deposit criterion holds.
void CollapseScenario::update_rest(double t, RunState& state) const {
  const double energy = state.last.kinetic_energy;
  const bool stop = spec_.numerics.stop_at_rest;
  if (t > gate_clear_time_ && energy > rest_energy_) state.rest_armed = true;
  if (state.rest_armed && energy < rest_energy_) {
    if (state.rest_since < 0.0) state.rest_since = t;
    if (stop && spec_.numerics.rest_criterion == api::numerics_rest_criterion::kinetic_energy &&
        t - state.rest_since >= rest_duration_)
      state.stopped_at_rest = true;
  } else {
    state.rest_since = -1.0;
  }
  if (stop && spec_.numerics.rest_criterion == api::numerics_rest_criterion::deposit && deposit_->at_rest())
    state.stopped_at_rest = true;
}

SnapshotRecord CollapseScenario::snapshot() {
  const double t = dem_->time();
  return snapshot_record(t, t / time_scale_, dem_->particles(),
                         water_ ? water_->snapshot_fields() : std::vector<io::SnapshotField>{});
}

// The grains, and the grid fields (those of the water of a coupled run; otherwise the solid fraction of the
// grains on the tank grid), plus the local solid fraction over the packing's phi0, the quantity of the
// paper's Fig. 14 (derived here from solid_fraction, so a resumed run rewrites it bitwise).
void CollapseScenario::write_snapshot(io::ResultWriter& writer, std::size_t k, const SnapshotRecord& record) {
  std::vector<io::SnapshotField> fields = field_views(record);
  mapping::SolidFractionResult dry_solid;
  if (fields.empty()) {
    const dem::ParticleStore& p = record.particles;
    dry_solid = mapping::solid_fraction_field({p.x, p.y, p.z, p.radius}, grid_);
    const std::vector<std::size_t> dims = {static_cast<std::size_t>(grid_.cells[2]),
                                           static_cast<std::size_t>(grid_.cells[1]),
                                           static_cast<std::size_t>(grid_.cells[0])};
    fields.push_back({"solid_fraction", "1", dims, dry_solid.solid_fraction});
  }
  std::vector<double> over_phi0;
  for (const auto& f : fields) {
    if (f.name != "solid_fraction" || !(phi0_ > 0.0)) continue;
    over_phi0.resize(f.values.size());
    for (std::size_t c = 0; c < over_phi0.size(); ++c) over_phi0[c] = f.values[c] / phi0_;
    fields.push_back({"solid_fraction_over_phi0", "1", f.dims, over_phi0});
    break;
  }
  write_record(writer, k, record, fields);
}

void CollapseScenario::advance(double next_output, const std::function<bool()>& keep_going) {
  const double t = dem_->time();
  const auto steps_to_event =
      static_cast<std::uint64_t>(std::max(1.0, std::ceil((next_output - t) / dt_ - 1e-9)));
  if (water_)  // whole CFD steps, each with its DEM sub-steps, landing on the next output time
    water_->advance_to(t + static_cast<double>(steps_to_event) * dt_, max_cfd_step_, keep_going);
  else
    dem_->run(std::min(steps_to_event, max_chunk_));
}

void CollapseScenario::save(Checkpoint& checkpoint) const {
  checkpoint.set_section("dem", dem::encode_engine_state(dem_->capture_state()));
  if (water_) {
    checkpoint.set_section("fluid", water_->fluid_section());
    checkpoint.set_section("coupling", water_->coupling_section());
  }
}

void CollapseScenario::finish(RunSummary& summary, const RunState& state) {
  summary.final_front_x = state.last.front_x;
  summary.final_runout_over_l0 = (state.last.front_x - l0_) / l0_;
  summary.final_runout_over_h0 = (state.last.front_x - l0_) / h0_;
  summary.final_max_height = state.last.max_height;
  if (state.rest_since >= 0.0) summary.T_at_rest = state.rest_since / time_scale_;
  deposit_->fill(summary);
  summary.ranks = dem_->layout();
  const double max_overlap_ratio = dem_->max_overlap_ratio();
  if (max_overlap_ratio > 0.01)
    summary.warnings.push_back("the largest overlap reached " + std::to_string(100.0 * max_overlap_ratio) +
                               "% of d (more than 1%): stiffen the grains or shorten the time step");
}

nlohmann::json CollapseScenario::ranks_progress() const {
  const CollapseDem::Layout ranks = dem_->layout();
  if (ranks.ranks <= 1) return nullptr;
  return {{"ranks", ranks.ranks},
          {"rank_grid", {ranks.px, ranks.py}},
          {"migrations", ranks.migrations},
          {"imbalance", ranks.imbalance},
          {"worst_imbalance", ranks.worst_imbalance}};
}

void CollapseScenario::write_attributes(io::ResultWriter& writer, const RunState&) const {
  writer.set_attribute("gate", std::string("DEM side only (as in the paper)"));
  writer.set_attribute("rest_criterion", deposit_->criterion());
  const CollapseDem::Layout ranks = dem_->layout();
  writer.set_attribute("ranks", static_cast<std::int64_t>(ranks.ranks));
  writer.set_attribute("rank_grid", std::to_string(ranks.px) + " x " + std::to_string(ranks.py));
  writer.set_attribute("worst_imbalance", ranks.worst_imbalance);
  if (water_) water_->write_attributes(writer);
}

}  // namespace

std::unique_ptr<Scenario> make_collapse(const ScenarioSetup& setup, RunState&, RunSummary& summary) {
  setup.report(Progress{"packing", 0.0, 0.0, 0.0, setup.wall_s(), 0.0, 0.0, nullptr, nullptr});
  const dem::PackingConfig packing = packing_config(setup.spec, setup.threads);
  const bool coupled = setup.spec.fluid.depth > 0.0 || setup.spec.fluid.air_in_dry_runs;
  std::optional<dem::EngineState> resumed;
  dem::ParticleStore grains;
  if (setup.resume) {
    const Checkpoint& c = *setup.resume;
    const bool has_fluid = c.section("fluid") || c.section("coupling");
    if (coupled && !(c.section("fluid") && c.section("coupling")))
      throw CheckpointMismatch(setup.what +
                               " lacks the \"fluid\" or \"coupling\" section that a run with water or air "
                               "continues from");
    if (!coupled && has_fluid)
      throw CheckpointMismatch(setup.what +
                               " holds the fluid of a run with water or air, but this run is DEM only");
    resumed = dem::decode_engine_state(required_section(c, "dem", setup.what, "a collapse"), setup.what);
  } else {
    auto packed = packed_grains(setup, packing, summary);
    if (!packed) {  // nothing to keep: no packing is cached and no result is written
      summary.status = "cancelled";
      summary.wall_time_s = setup.wall_s();
      summary.packing_wall_s = summary.wall_time_s;
      summary.warnings.push_back("cancelled while packing: no result file was written");
      return nullptr;
    }
    grains = std::move(*packed);
  }
  summary.grains = static_cast<std::int64_t>(resumed ? resumed->particles.size() : grains.size());
  return std::make_unique<CollapseScenario>(setup, std::move(grains), resumed ? &*resumed : nullptr, summary);
}

}  // namespace grainflow::run
