#include "dem_case.hpp"

#include <stdexcept>

namespace grainflow::run {

double dem_time_step(const api::JobSpec& s) {
  if (s.numerics.dem_dt) return *s.numerics.dem_dt;
  dem::Material grain{"grain", s.grains.density, s.grains.youngs_modulus, s.grains.poisson_ratio};
  const double smallest_radius = 0.5 * s.grains.diameter * (1.0 - s.grains.size_spread);
  return s.numerics.dem_dt_rayleigh_fraction * dem::rayleigh_time(smallest_radius, grain);
}

dem::Interaction grain_grain_interaction(const api::JobSpec& s) {
  return dem::Interaction{s.grains.restitution, s.grains.friction, s.grains.rolling_friction};
}

dem::Interaction grain_wall_interaction(const api::JobSpec& s) {
  return dem::Interaction{s.grains.wall_restitution.value_or(s.grains.restitution), s.grains.wall_friction,
                          s.grains.rolling_friction};
}

dem::NormalModel normal_model(const api::JobSpec& s) {
  // The spec's names and the solver's registry (contact/normal_models.hpp) list the same models
  // (DemCase.EveryContactModelOfTheSpecIsRegistered).
  const std::string_view name = api::enum_name(s.grains.contact_model);
  const auto m = dem::parse_normal_model(name);
  if (!m)
    throw std::invalid_argument("grains.contact_model: \"" + std::string(name) + "\" has no solver model");
  return *m;
}

void check_supported(const api::JobSpec& s) {
  // Every scenario kind of the parameter table has a runner: a kind added without one fails -Wswitch here.
  switch (s.scenario.kind) {
    case api::scenario_kind::collapse:
    case api::scenario_kind::settling:
    case api::scenario_kind::dam_break:
      return;
  }
  throw std::invalid_argument("cannot run this spec yet: scenario.kind is not run by this build");
}

dem::PackingConfig packing_config(const api::JobSpec& s, int threads) {
  dem::PackingConfig p;
  p.column_length = s.column.l0;
  p.column_height = s.column.h0;
  p.width = s.tank.width;
  p.side_walls = s.tank.sides == api::tank_sides::walls;
  p.diameter = s.grains.diameter;
  p.size_spread = s.grains.size_spread;
  p.phi_target = s.column.phi0;
  p.grain = dem::Material{"grain", s.grains.density, s.grains.youngs_modulus, s.grains.poisson_ratio};
  // The tank walls and the gate are of the same glass as the beads; their friction is grains.wall_friction.
  p.wall = p.grain;
  p.wall.name = "wall";
  p.grain_grain = grain_grain_interaction(s);
  p.grain_wall = grain_wall_interaction(s);
  p.normal_model = normal_model(s);
  p.characteristic_velocity = s.grains.characteristic_velocity;
  // Fill friction: the explicit value, else the one calibrated to reach the target column.phi0
  // (dem::fill_friction_for, docs/dem.md "Packing"): 0.1 + 0.25 s at phi0 = 0.61, as every preset packs;
  // higher for looser targets. The run warns when phi0 is missed by more than 0.01.
  // Rolling friction while filling: the calibrated one (0 down to phi0 ~ 0.567), none with an explicit
  // column.fill_friction.
  const dem::FillFriction calibrated = dem::fill_friction_for(s.column.phi0, s.grains.size_spread);
  p.fill_friction = s.column.fill_friction ? *s.column.fill_friction : calibrated.sliding;
  p.fill_rolling_friction = s.column.fill_friction ? 0.0 : calibrated.rolling;
  p.dt = dem_time_step(s);
  p.skin = s.numerics.neighbor_skin * s.grains.diameter;
  p.gate_thickness = s.gate.thickness;
  p.seed = static_cast<std::uint64_t>(s.numerics.seed);
  p.strips = static_cast<int>(s.grains.strips);
  p.threads = threads;
  return p;
}

void set_tank_and_step(dem::EngineConfig& e, const api::JobSpec& s, int threads) {
  e.dt = dem_time_step(s);
  e.skin = s.numerics.neighbor_skin * s.grains.diameter;
  e.threads = threads;
  e.tank.length = s.tank.length;
  e.tank.width = s.tank.width;
  e.tank.height = s.tank.height;
  e.tank.periodic_y = s.tank.sides == api::tank_sides::periodic;
}

dem::EngineConfig collapse_config(const api::JobSpec& s, const dem::PackingConfig& packing, int threads) {
  dem::EngineConfig e = dem::packing_engine_config(packing);
  set_tank_and_step(e, s, threads);
  e.gate.mode =
      s.gate.release == api::gate_release::instantaneous ? dem::GateMode::instant : dem::GateMode::lifting;
  e.gate.face_x = s.column.l0;
  e.gate.thickness = s.gate.thickness;
  e.gate.lift_speed = s.gate.speed;
  e.gate.lift_start = 0.0;
  return e;
}

}  // namespace grainflow::run
