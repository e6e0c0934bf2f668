#include "coupled_case.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "dem_case.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/coupling/coupling_state.hpp"
#include "grainflow/solver/coupling/drag_models.hpp"
#include "grainflow/solver/dem/binary_io.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/fluid/fluid_state.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "run_loop.hpp"

namespace grainflow::run {

namespace {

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
  const bool slab = s.tank.sides == api::tank_sides::periodic;
  const int nx = cells_along(s.tank.length, h, "tank.length", false);
  const int ny = cells_along(s.tank.width, h, "tank.width", slab);
  const int nz = cells_along(s.tank.height, h, "tank.height", false);
  c.grid = fluid::Grid::box({nx, ny, nz}, {s.tank.length, s.tank.width, s.tank.height});
  c.bc = fluid::Boundaries::open_tank();  // walls at x and the floor, periodic y, open top
  if (!slab) c.bc.at(1, 0).kind = c.bc.at(1, 1).kind = fluid::BcKind::kWall;
  c.water = {s.fluid.water_density, s.fluid.water_viscosity};
  c.air = {s.fluid.air_density, s.fluid.air_viscosity};
  c.gravity = {0.0, 0.0, -physical_constants::gravity};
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
  c.drag_model = coupling::drag_model_from_name(api::enum_name(s.fluid.drag_model));
  if (s.numerics.coupling_interval) c.coupling_interval = *s.numerics.coupling_interval;
  return c;
}

namespace {

// Every floor cell's pressure, column by column along x (those under the column, x < l0, first).
std::vector<double> floor_pressures(const fluid::FluidSolver& fluid) {
  const fluid::Grid& g = fluid.grid();
  std::vector<double> p;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j) p.push_back(fluid.cell_pressure(i, j, 0));
  return p;
}

}  // namespace

SubmergedTank::SubmergedTank(const api::JobSpec& spec, dem::Engine& engine)
    : spec_(spec), fluid_(std::make_unique<fluid::FluidSolver>(tank_fluid_config(spec))) {
  set_still_water(*fluid_, spec.fluid.depth);
  coupling_ = std::make_unique<coupling::CfdDemCoupling>(engine, *fluid_, coupling_config(spec));
  basal_still_ = floor_pressures(*fluid_);
  warnings_ = coupling_->warnings();
}

SubmergedTank::SubmergedTank(const api::JobSpec& spec, CoupledOnRanks& ranks,
                             const dem::ParticleStore& grains, double dem_dt, bool resumed)
    : spec_(spec), fluid_(std::make_unique<fluid::FluidSolver>(tank_fluid_config(spec))), ranks_(&ranks) {
  set_still_water(*fluid_, spec.fluid.depth);
  basal_still_ = floor_pressures(*fluid_);
  warnings_ =
      coupling::coupling_warnings(grains, fluid_->grid(), fluid_->config(), coupling_config(spec), dem_dt);
  if (!resumed) {
    ranks_->start(*fluid_, nullptr);
    stale_ = true;
  }
}

void SubmergedTank::refresh() const {
  if (!ranks_ || !stale_) return;
  ranks_->gather(*fluid_, void_fraction_);
  stale_ = false;
}

const std::vector<double>& SubmergedTank::void_fraction() const {
  if (!ranks_) return coupling_->void_fraction();
  refresh();
  return void_fraction_;
}

void SubmergedTank::advance_to(double t, double max_cfd_step, const std::function<bool()>& keep_going) {
  if (ranks_) {
    ranks_->advance_to(t, max_cfd_step, keep_going);
    stale_ = true;
    return;
  }
  coupling_->advance_to(t, max_cfd_step, keep_going);
}

std::vector<double> SubmergedTank::water_surface(std::span<const double> x) const {
  refresh();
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
  refresh();
  const fluid::Grid& g = fluid_->grid();
  double sum = 0.0;
  std::size_t n = 0;
  for (int i = 0; i < g.n[0] && g.center(0, i) < spec_.column.l0; ++i)
    for (int j = 0; j < g.n[1]; ++j, ++n) sum += fluid_->cell_pressure(i, j, 0) - basal_still_[n];
  return n ? sum / static_cast<double>(n) : 0.0;
}

double SubmergedTank::basal_excess_pore_pressure(double x0, double x1) const {
  refresh();
  const fluid::Grid& g = fluid_->grid();
  double sum = 0.0;
  std::size_t n = 0;
  auto add_column = [&](int i) {
    for (int j = 0; j < g.n[1]; ++j, ++n)
      sum += fluid_->cell_pressure(i, j, 0) - basal_still_[static_cast<std::size_t>(i * g.n[1] + j)];
  };
  for (int i = 0; i < g.n[0]; ++i)
    if (g.center(0, i) >= x0 && g.center(0, i) <= x1) add_column(i);
  if (n == 0)
    add_column(
        std::clamp(static_cast<int>(std::floor((0.5 * (x0 + x1) - g.origin[0]) / g.h[0])), 0, g.n[0] - 1));
  return sum / static_cast<double>(n);
}

std::string SubmergedTank::fluid_section() const {
  refresh();
  return fluid::encode_fluid_state(fluid_->capture_state());
}

std::string SubmergedTank::coupling_section() const {
  dem::BinaryWriter w;
  const coupling::CouplingState state =
      ranks_ ? ranks_->capture_state(fluid(), void_fraction()) : coupling_->capture_state();
  w.put_string(coupling::encode_coupling_state(state));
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
  basal_still_ = std::move(basal);
  if (ranks_) {
    ranks_->start(*fluid_, &c);
    stale_ = true;
    return;
  }
  coupling_->restore_state(c);
}

std::vector<io::SnapshotField> fluid_snapshot_fields(const fluid::FluidSolver& fluid,
                                                     const std::vector<double>* void_fraction,
                                                     FluidFieldBuffers& b) {
  const fluid::Grid& g = fluid.grid();
  const std::size_t n = static_cast<std::size_t>(g.cells());
  b.solid.resize(void_fraction ? n : 0);
  b.water.resize(n);
  b.pressure.resize(n);
  b.velocity.resize(3 * n);
  std::size_t c = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i, ++c) {
        if (void_fraction) b.solid[c] = 1.0 - (*void_fraction)[c];
        b.water[c] = fluid.alpha1()(i, j, k);
        b.pressure[c] = fluid.dynamic_pressure()(i, j, k);
        const fluid::Vec3 u = fluid.cell_velocity(i, j, k);
        for (std::size_t d = 0; d < 3; ++d) b.velocity[3 * c + d] = u[d];
      }
  const std::vector<std::size_t> dims{static_cast<std::size_t>(g.n[2]), static_cast<std::size_t>(g.n[1]),
                                      static_cast<std::size_t>(g.n[0])};
  std::vector<std::size_t> dims3 = dims;
  dims3.push_back(3);
  std::vector<io::SnapshotField> fields;
  if (void_fraction) fields.push_back({"solid_fraction", "1", dims, b.solid});
  fields.push_back({"alpha_water", "1", dims, b.water});
  fields.push_back({"velocity", "m/s", dims3, b.velocity});
  fields.push_back({"pressure_dynamic", "Pa", dims, b.pressure});
  return fields;
}

std::vector<io::SnapshotField> SubmergedTank::snapshot_fields() {
  const std::vector<double>& af = void_fraction();
  return fluid_snapshot_fields(*fluid_, &af, fields_);
}

void SubmergedTank::write_attributes(io::ResultWriter& writer) const {
  const coupling::CouplingCost cost = ranks_ ? ranks_->cost() : coupling_->cost();
  writer.set_attribute(
      "coupling",
      "CFDEM model A: " + std::string(coupling::drag_model_description(coupling_config(spec_).drag_model)) +
          ", -V_p grad P");
  writer.set_attribute("cost_split_s", "dem " + std::to_string(cost.dem_s) + ", void_fraction " +
                                           std::to_string(cost.void_fraction_s) + ", forces " +
                                           std::to_string(cost.forces_s) + ", fluid " +
                                           std::to_string(cost.fluid_s));
}

// --- the settling grain (paper §4.2) ---------------------------------------------------------------------

namespace {

// One grain released at rest settling.release_height above still water of depth fluid.depth, above the
// middle of the box.
dem::ParticleStore settling_grain(const api::JobSpec& spec) {
  const double r = 0.5 * spec.grains.diameter;
  const double z0 = spec.fluid.depth + spec.settling.release_height;
  if (z0 + r > spec.tank.height)
    throw std::invalid_argument("settling.release_height: the grain (top at " + std::to_string(z0 + r) +
                                " m) must start inside the tank (tank.height " +
                                std::to_string(spec.tank.height) + " m)");
  dem::ParticleStore grains;
  grains.add(0, {0.5 * spec.tank.length, 0.5 * spec.tank.width, z0}, r, spec.grains.density);
  return grains;
}

dem::EngineConfig settling_config(const api::JobSpec& spec, int threads) {
  dem::EngineConfig ecfg;
  ecfg.gravity = {0.0, 0.0, -physical_constants::gravity};
  set_tank_and_step(ecfg, spec, threads);
  return ecfg;
}

dem::MaterialSet settling_materials(const api::JobSpec& spec) {
  const dem::Material glass{"grain", spec.grains.density, spec.grains.youngs_modulus,
                            spec.grains.poisson_ratio};
  dem::MaterialSet materials =
      dem::MaterialSet::single(glass, grain_grain_interaction(spec), glass, grain_wall_interaction(spec));
  materials.normal_model = normal_model(spec);
  materials.characteristic_velocity = spec.grains.characteristic_velocity;
  return materials;
}

// Terminal velocity of the grain in unbounded water with the same drag law (alpha_f = 1), by bisection.
double terminal_velocity(const api::JobSpec& spec) {
  const double d = spec.grains.diameter, V = std::numbers::pi * d * d * d / 6.0;
  const double weight = (spec.grains.density - spec.fluid.water_density) * V * physical_constants::gravity;
  double lo = 0.0, hi = 100.0;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    const coupling::DragCoefficient c =
        coupling::drag_coefficient(coupling::drag_model_from_name(api::enum_name(spec.fluid.drag_model)), d,
                                   spec.fluid.water_density, spec.fluid.water_viscosity, 1.0, v);
    (c.beta * v > weight ? hi : lo) = v;
  }
  return 0.5 * (lo + hi);
}

// Series t, T (T = t / sqrt(fluid.depth / g)), particle_z, particle_vz, void_fraction_at_grain; snapshots
// with the fields. The grain and the water advance one CFD step (of the coupling's own length) at a time;
// each output is written at the first step at or past its time.
class SettlingScenario final : public Scenario {
 public:
  SettlingScenario(const ScenarioSetup& setup, RunSummary& summary)
      : spec_(setup.spec),
        est_(api::estimate(spec_)),
        engine_(settling_config(spec_, setup.threads), settling_materials(spec_), settling_grain(spec_)),
        tank_(spec_, engine_) {
    if (!setup.resume) {
      summary.warnings = tank_.warnings();
      for (const auto& w : engine_.warnings()) summary.warnings.push_back(w);
      return;
    }
    const Checkpoint& c = *setup.resume;
    const dem::EngineState grain =
        dem::decode_engine_state(required_section(c, "dem", setup.what, "a settling run"), setup.what);
    const std::string& fluid = required_section(c, "fluid", setup.what, "a settling run");
    const std::string& coupling = required_section(c, "coupling", setup.what, "a settling run");
    restore_or_mismatch([&] {
      engine_.restore_state(grain);
      tank_.restore_sections(fluid, coupling, setup.what);
    });
  }

  const char* phase() const override { return "settling"; }
  double time() const override { return tank_.coupling().time(); }
  double time_scale() const override { return est_.time_scale; }
  double end_time() const override { return est_.end_time; }
  double time_tolerance() const override { return 1e-12; }
  std::uint64_t particle_steps() const override { return engine_.stats().steps; }
  SeriesColumns series_columns() const override {
    return {
        {"t", "s"}, {"T", "1"}, {"particle_z", "m"}, {"particle_vz", "m/s"}, {"void_fraction_at_grain", "1"}};
  }
  void configure(io::ResultWriter& writer) override {
    const fluid::Grid& grid = tank_.fluid().grid();
    const double origin[3] = {grid.origin[0], grid.origin[1], grid.origin[2]};
    const double spacing[3] = {grid.h[0], grid.h[1], grid.h[2]};
    writer.set_grid(origin, spacing);
  }
  void replay(io::ResultWriter&, const RunState&) override {}
  SeriesRow measure(io::ResultWriter&, RunState&, bool) override {
    const double t = time();
    const dem::ParticleStore& p = engine_.particles();
    return {{"t", t},
            {"T", t / est_.time_scale},
            {"particle_z", p.z[0]},
            {"particle_vz", p.vz[0]},
            {"void_fraction_at_grain", tank_.coupling().void_fraction_at_grain(0)}};
  }
  SnapshotRecord snapshot() override {
    return snapshot_record(time(), time() / est_.time_scale, engine_.particles(), tank_.snapshot_fields());
  }
  void write_snapshot(io::ResultWriter& writer, std::size_t k, const SnapshotRecord& record) override {
    write_record(writer, k, record, field_views(record));
  }
  // The grain rests on the floor: nothing more to see.
  bool at_rest(const RunState&) const override {
    const dem::ParticleStore& p = engine_.particles();
    return spec_.numerics.stop_at_rest && p.z[0] < 1.05 * (0.5 * spec_.grains.diameter) &&
           std::abs(p.vz[0]) < 1e-4;
  }
  void advance(double, const std::function<bool()>&) override { tank_.step(); }
  void save(Checkpoint& c) const override {
    c.set_section("dem", dem::encode_engine_state(engine_.capture_state()));
    c.set_section("fluid", tank_.fluid_section());
    c.set_section("coupling", tank_.coupling_section());
  }
  void finish(RunSummary&, const RunState&) override {}
  void write_attributes(io::ResultWriter& writer, const RunState& state) const override {
    tank_.write_attributes(writer);
    writer.set_attribute("terminal_velocity_reference", terminal_velocity(spec_));
    writer.set_attribute("cfd_steps", static_cast<std::int64_t>(state.steps));
  }

 private:
  const api::JobSpec& spec_;
  const api::SpecEstimate est_;
  dem::Engine engine_;
  SubmergedTank tank_;
};

}  // namespace

std::unique_ptr<Scenario> make_settling(const ScenarioSetup& setup, RunState&, RunSummary& summary) {
  summary.grains = 1;
  return std::make_unique<SettlingScenario>(setup, summary);
}

}  // namespace grainflow::run
