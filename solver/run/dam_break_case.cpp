#include "dam_break_case.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "coupled_case.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/fluid/fluid_state.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "run_loop.hpp"

namespace grainflow::run {

namespace {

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

namespace {

// Martin & Moyce (1952): the front Z = z/a against T = n t sqrt(g/a), n^2 = height/a; the residual height
// H = eta/height against tau = t sqrt(g/a). The fluid takes the controller's steps (each output is written at
// the first step at or past its time, with its real t), the last one shortened to land on the end time.
//
// On MPI ranks (setup.options.fluid_on_ranks) the boxes step and fluid_ is the whole grid on rank 0: set up
// (or restored) there, scattered to the boxes, and refreshed from them (whole()) before a measure, a
// snapshot, a checkpoint or the summary.
class DamBreakScenario final : public Scenario {
 public:
  DamBreakScenario(const ScenarioSetup& setup, const RunState& state);

  const char* phase() const override { return "dam_break"; }
  double time() const override { return ranks_ ? ranks_->time() : fluid_.time(); }
  double time_scale() const override { return est_.time_scale; }
  double end_time() const override { return est_.end_time; }
  double time_tolerance() const override { return 1e-12; }
  std::uint64_t particle_steps() const override { return 0; }
  SeriesColumns series_columns() const override {
    return {{"t", "s"},
            {"T", "1"},
            {"T_mm", "1"},
            {"tau_mm", "1"},
            {"water_front_x", "m"},
            {"water_front_over_a", "1"},
            {"residual_height_over_height", "1"},
            {"max_speed", "m/s"},
            {"water_volume", "m^3"}};
  }
  void configure(io::ResultWriter& writer) override {
    const fluid::Grid& grid = fluid_.grid();
    const double origin[3] = {grid.origin[0], grid.origin[1], grid.origin[2]};
    const double spacing[3] = {grid.h[0], grid.h[1], grid.h[2]};
    writer.set_grid(origin, spacing);
  }
  void replay(io::ResultWriter&, const RunState&) override {}
  SeriesRow measure(io::ResultWriter&, RunState&, bool) override {
    const fluid::FluidSolver& fluid = whole();
    const double t = fluid.time();
    front_ = water_front_x(fluid);
    return {{"t", t},
            {"T", t / est_.time_scale},
            {"T_mm", n_mm_ * rate_tau_ * t},
            {"tau_mm", rate_tau_ * t},
            {"water_front_x", front_},
            {"water_front_over_a", front_ / a_},
            {"residual_height_over_height", residual_column_height(fluid) / height_},
            {"max_speed", fluid.max_speed()},
            {"water_volume", fluid.water_volume()}};
  }
  SnapshotRecord snapshot() override {
    const fluid::FluidSolver& fluid = whole();
    return snapshot_record(fluid.time(), fluid.time() / est_.time_scale, dem::ParticleStore{},
                           fluid_snapshot_fields(fluid, nullptr, fields_));
  }
  void write_snapshot(io::ResultWriter& writer, std::size_t k, const SnapshotRecord& record) override {
    write_record(writer, k, record, field_views(record));
  }
  bool at_rest(const RunState&) const override { return false; }
  void advance(double, const std::function<bool()>&) override {
    if (ranks_) {
      ranks_->step(std::min(ranks_->suggest_time_step(), est_.end_time - ranks_->time()));
      stale_ = true;
      return;
    }
    fluid_.step(std::min(fluid_.suggest_time_step().chosen, est_.end_time - fluid_.time()));
  }
  void save(Checkpoint& c) const override {
    c.set_section("fluid", fluid::encode_fluid_state(whole().capture_state()));
  }
  nlohmann::json ranks_progress() const override {
    if (!ranks_) return nullptr;
    const FluidOnRanks::Layout l = ranks_->layout();
    return {{"ranks", l.ranks}, {"rank_grid", {l.px, l.py}}};
  }
  void finish(RunSummary& summary, const RunState&) override {
    summary.final_front_x = front_;
    if (ranks_) {
      const FluidOnRanks::Layout l = ranks_->layout();
      summary.ranks.ranks = l.ranks;
      summary.ranks.px = l.px;
      summary.ranks.py = l.py;
    }
    const double volume_error = whole().water_volume() / volume0_ - 1.0;
    if (std::abs(volume_error) > 1e-6)
      summary.warnings.push_back("the water volume changed by " + std::to_string(volume_error * 100.0) +
                                 "% (water left through the open top?)");
  }
  void write_attributes(io::ResultWriter& writer, const RunState&) const override {
    writer.set_attribute("cfd_steps", static_cast<std::int64_t>(whole().steps()));
    if (ranks_) {
      const FluidOnRanks::Layout l = ranks_->layout();
      writer.set_attribute("ranks", static_cast<std::int64_t>(l.ranks));
      writer.set_attribute("rank_grid", std::to_string(l.px) + " x " + std::to_string(l.py));
    }
  }

 private:
  // The whole grid's fluid, current: on ranks gathered from the boxes when they have stepped since.
  const fluid::FluidSolver& whole() const {
    if (ranks_ && stale_) {
      ranks_->gather(fluid_);
      stale_ = false;
    }
    return fluid_;
  }

  const api::SpecEstimate est_;
  const double a_, height_, n_mm_, rate_tau_;
  mutable fluid::FluidSolver fluid_;     // the whole grid (on ranks: rank 0's copy, see whole())
  std::unique_ptr<FluidOnRanks> ranks_;  // the boxes on MPI ranks, or null
  mutable bool stale_ = false;           // the boxes have stepped since fluid_ was refreshed
  double volume0_ = 0.0;                 // the water of t = 0
  double front_ = 0.0;                   // the newest series row's water_front_x
  FluidFieldBuffers fields_;

  void start_on_ranks(const ScenarioSetup& setup) {
    if (!setup.options.fluid_on_ranks) return;
    ranks_ = setup.options.fluid_on_ranks(tank_fluid_config(setup.spec));
    ranks_->scatter(fluid_);
  }
};

DamBreakScenario::DamBreakScenario(const ScenarioSetup& setup, const RunState& state)
    : est_(api::estimate(setup.spec)),
      a_(setup.spec.dam_break.width),
      height_(setup.spec.dam_break.height),
      n_mm_(std::sqrt(height_ / a_)),
      rate_tau_(std::sqrt(physical_constants::gravity / a_)),
      fluid_(tank_fluid_config(setup.spec)) {
  const double a = a_, height = height_;
  fluid_.set_alpha1_indicator([a, height](double x, double, double z) { return x < a && z < height; });
  fluid_.set_hydrostatic_pressure();
  volume0_ = fluid_.water_volume();
  if (!setup.resume) {
    start_on_ranks(setup);
    return;
  }
  const fluid::FluidState resumed = fluid::decode_fluid_state(
      required_section(*setup.resume, "fluid", setup.what, "a dam break"), setup.what + " (fluid section)");
  restore_or_mismatch([&] { fluid_.restore_state(resumed); });
  start_on_ranks(setup);
  const std::size_t cols = state.series_names.size();
  const auto column = std::find(state.series_names.begin(), state.series_names.end(), "water_front_x");
  if (cols > 0 && column != state.series_names.end() && state.series_rows.size() >= cols)
    front_ = state.series_rows[state.series_rows.size() - cols +
                               static_cast<std::size_t>(column - state.series_names.begin())];
}

}  // namespace

std::unique_ptr<Scenario> make_dam_break(const ScenarioSetup& setup, RunState& state, RunSummary&) {
  const api::JobSpec& spec = setup.spec;
  if (spec.dam_break.width >= spec.tank.length || spec.dam_break.height >= spec.tank.height)
    throw std::invalid_argument(
        "dam_break.width and dam_break.height: the column (" + std::to_string(spec.dam_break.width) + " x " +
        std::to_string(spec.dam_break.height) + " m) must fit inside the tank (" +
        std::to_string(spec.tank.length) + " x " + std::to_string(spec.tank.height) + " m)");
  return std::make_unique<DamBreakScenario>(setup, state);
}

}  // namespace grainflow::run
