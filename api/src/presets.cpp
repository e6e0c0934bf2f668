#include "grainflow/api/presets.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/parameter.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/api/validation.hpp"

namespace grainflow::api {
namespace {

constexpr std::array<PresetInfo, 9> presets_table = {{
    {"D1", "Dry collapse, a = 0.50: l0 = 0.0975 m, h0 = 0.049 m (paper Table 1)"},
    {"D2", "Dry collapse, a = 1.46: l0 = 0.0575 m, h0 = 0.084 m (paper Table 1)"},
    {"S1", "Submerged collapse, a = 0.50, water depth 0.07 m (paper Table 1)"},
    {"S2", "Submerged collapse, a = 1.46, water depth 0.10 m (paper Table 1)"},
    {"S1-loose",
     "S1 packed loose, phi0 = 0.56 (Rondon et al. 2011: fast, far, positive basal pore pressure)"},
    {"S1-dense", "S1 packed dense, phi0 = 0.60 (Rondon et al. 2011: dilates, creeps, about half the runout)"},
    {"D1-loose", "D1 packed loose, phi0 = 0.56 (the dry reference for S1-loose)"},
    {"settling",
     "One grain (r = 0.1 mm) released 1 mm above 4 mm of still water in a 4x4x8 mm box (paper 4.2)"},
    {"dam_break", "Water column a = 0.05715 m, height 2a, no grains (Martin & Moyce 1952, n^2 = 2)"},
}};

// Paper Table 1 and section 3: glass beads d = 0.8 mm, rho = 2500, e = 0.9, nu = 0.45, mu = 0.4,
// phi0 = 0.61, tank 0.30 x 0.15 m, gate lifted at 1 m/s. Young's modulus softened 60 GPa -> 5e7 Pa
// (overlap < 1% d at these stresses; the Rayleigh step grows by sqrt(60e9/5e7) ~ 35x).
// Quasi-2-D: a periodic slab 5 d = 4 mm wide instead of the 0.1 m tank.
JobSpec paper_collapse(double l0, double h0, double water_depth) {
  JobSpec s;
  s.scenario.kind = scenario_kind::collapse;
  s.tank.length = 0.30;
  s.tank.height = 0.15;
  s.tank.width = 0.004;
  s.tank.sides = tank_sides::periodic;
  s.column.l0 = l0;
  s.column.h0 = h0;
  s.column.phi0 = 0.61;
  s.gate.release = gate_release::lift;
  s.gate.speed = 1.0;
  s.grains.diameter = 0.0008;
  s.grains.density = 2500.0;
  s.grains.youngs_modulus = 5e7;
  s.grains.poisson_ratio = 0.45;
  s.grains.restitution = 0.9;
  s.grains.friction = 0.4;
  s.grains.wall_friction = 0.4;
  // Rolling resistance calibrated, not fitted to runout: the repose test (test_dem_repose_slow, docs/dem.md
  // "Angle of repose") gives 19.7 deg at mu_r = 0.10 and 25.0 deg at 0.20 with mu = 0.4; the paper's measured
  // friction angle of its beads, 22 deg, lies at mu_r = 0.14 (linear between the two). Spheres without it
  // roll much further than the beads of the experiments (collapse-run issue).
  s.grains.rolling_friction = 0.14;
  s.fluid.depth = water_depth;
  s.fluid.water_density = 1000.0;
  s.fluid.water_viscosity = 1e-3;
  s.numerics.cell_size = 0.0025;  // paper 4.3: 3.125 d
  // Dry collapses stop by T ~ 3-6; submerged ones take about twice as long (paper 4.3).
  s.numerics.end_T = water_depth > 0.0 ? 20.0 : 10.0;
  return s;
}

JobSpec settling_case() {
  JobSpec s;
  s.scenario.kind = scenario_kind::settling;
  s.tank.length = 0.004;
  s.tank.width = 0.004;
  s.tank.height = 0.008;
  s.tank.sides = tank_sides::walls;
  s.grains.diameter = 0.0002;
  s.grains.density = 2500.0;
  s.fluid.depth = 0.004;
  s.fluid.water_density = 1000.0;
  s.fluid.water_viscosity = 1e-3;
  s.fluid.air_density = 1.0;
  s.fluid.air_viscosity = 1e-5;
  s.settling.release_height = 0.001;
  s.numerics.cell_size = 0.0005;  // 2.5 d, as in the paper
  s.numerics.end_time = 0.25;     // ~0.015 s of fall in air, then ~0.15 s to cross 4 mm of water
  s.output.series_interval_T = 0.01;
  return s;
}

JobSpec dam_break_case() {
  JobSpec s;
  s.scenario.kind = scenario_kind::dam_break;
  s.tank.length = 0.6;
  s.tank.height = 0.3;
  s.numerics.cell_size = 0.6 / 210.0;   // 210 x 105 cells, 40 over the column height
  s.tank.width = s.numerics.cell_size;  // one periodic cell: 2-D
  s.tank.sides = tank_sides::periodic;
  s.dam_break.width = 0.05715;
  s.dam_break.height = 2.0 * 0.05715;
  s.fluid.depth = 0.0;
  s.numerics.end_time = 0.3;  // covers Martin & Moyce's data (T = t sqrt(2g/a) <= 3.3, tau <= 3.44)
  return s;
}

// Multiplies the grain size by k, with everything that must follow it.
void scale_grains(JobSpec& s, double k) {
  s.grains.diameter *= k;
  s.numerics.cell_size *= k;  // keeps cell / d
  if (s.tank.sides == tank_sides::periodic)
    s.tank.width *= k;                             // keeps the slab at the same number of grains wide
  if (s.numerics.dem_dt) *s.numerics.dem_dt *= k;  // the Rayleigh time scales with r
  if (s.numerics.coupling_interval) *s.numerics.coupling_interval *= k;  // Courant scales with the cell
}

// Coarsens the grid of a grain-free (or single-grain) case by k.
void scale_grid(JobSpec& s, double k) {
  s.numerics.cell_size *= k;
  if (s.tank.sides == tank_sides::periodic && s.tank.width <= s.numerics.cell_size / k * 1.000001)
    s.tank.width *= k;
  if (s.numerics.coupling_interval) *s.numerics.coupling_interval *= k;
}

}  // namespace

std::span<const PresetInfo> preset_list() {
  return presets_table;
}

bool make_preset(std::string_view name, JobSpec& spec) {
  if (name == "D1")
    spec = paper_collapse(0.0975, 0.049, 0.0);
  else if (name == "D2")
    spec = paper_collapse(0.0575, 0.084, 0.0);
  else if (name == "S1")
    spec = paper_collapse(0.0975, 0.049, 0.07);
  else if (name == "S2")
    spec = paper_collapse(0.0575, 0.084, 0.10);
  else if (name == "S1-loose" || name == "S1-dense" || name == "D1-loose") {
    // Rondon, Pouliquen & Aussillous (2011, J. Fluid Mech. 682): loose columns phi0 ~ 0.55, dense ~ 0.60
    // (their range 0.55-0.61). Loose is 0.56 here, the loosest the calibrated fill reaches at rest
    // (dem::reachable_phi_range, docs/dem.md "Packing"); the fill friction comes from that calibration.
    spec = paper_collapse(0.0975, 0.049, name[0] == 'S' ? 0.07 : 0.0);
    spec.column.phi0 = name.ends_with("loose") ? 0.56 : 0.60;
  } else if (name == "settling")
    spec = settling_case();
  else if (name == "dam_break")
    spec = dam_break_case();
  else
    return false;
  std::string label(name);  // the enum's names are identifiers: S1-loose is labelled S1_loose
  std::replace(label.begin(), label.end(), '-', '_');
  spec.scenario.preset = enum_from_name<scenario_preset>(label);
  return true;
}

// What the resolutions change physically:
// - paper:  nothing; the preset's own grain size (d = 0.8 mm, ~43k grains in the 4 mm slab).
// - coarse: d x 3 (2.4 mm, ~4.8k grains). h0/d drops from 61 to 20 for D1, so the flow is coarser-grained
//           (fewer grains across the flowing layer) but the same continuum scalings apply; the slab stays
//           5 d wide and cells stay 3.125 d, so the coupling regime is unchanged. Stokes numbers grow by 9.
// - tiny:   d x 5 or more until the column holds at most 2000 grains (h0/d ~ 12 for D1), and the run ends
//           by T = 4: for tests and smoke runs only; runouts are qualitative.
// The dam break has no grains: coarse doubles and tiny quadruples the cell size (20 and 10 cells over the
// column height). The settling case is already small and stays as it is.
SpecReport apply_resolution(std::string_view resolution, JobSpec& spec) {
  SpecReport report;
  if (resolution != "paper" && resolution != "coarse" && resolution != "tiny") {
    report.error("resolution", "resolution: \"" + std::string(resolution) +
                                   "\" is not allowed (one of paper, coarse, tiny)");
    return report;
  }
  spec.scenario.resolution = enum_from_name<scenario_resolution>(resolution);
  if (resolution == "paper" || spec.scenario.kind == scenario_kind::settling) return report;
  if (spec.scenario.kind == scenario_kind::dam_break) {
    scale_grid(spec, resolution == "coarse" ? 2.0 : 4.0);
    return report;
  }
  if (resolution == "coarse") {
    scale_grains(spec, 3.0);
    return report;
  }
  scale_grains(spec, 5.0);
  constexpr std::int64_t tiny_max_grains = 2000;
  // Counted at the paper's phi0 = 0.61, so that a loose or dense variant keeps the grain size of its base
  // preset (S1-loose and S1-dense compare at one d).
  auto grains_at_paper_phi0 = [](JobSpec s) {
    s.column.phi0 = 0.61;
    return estimate(s).grains;
  };
  while (grains_at_paper_phi0(spec) > tiny_max_grains) scale_grains(spec, 1.1);
  if (spec.numerics.end_T > 4.0) spec.numerics.end_T = 4.0;
  spec.output.series_interval_T = 0.1;
  spec.output.snapshot_interval_T = 1.0;
  return report;
}

SpecReport build_spec(const SpecRequest& request, JobSpec& spec, const ValidationLimits& limits) {
  SpecReport report;
  spec = JobSpec{};
  if (!request.preset.empty() && !make_preset(request.preset, spec)) {
    std::string names;
    for (const auto& p : preset_list()) names += (names.empty() ? "" : ", ") + std::string(p.name);
    report.error("preset", "preset: \"" + request.preset + "\" is not a preset (one of " + names + ")");
    return report;
  }
  report.merge(apply_resolution(request.resolution.empty() ? "paper" : request.resolution, spec));
  if (!request.document.is_null()) report.merge(apply_json(request.document, spec));
  for (const auto& a : request.assignments) report.merge(apply_set(a, spec));
  if (!request.set_values.is_null()) {
    if (!request.set_values.is_object()) {
      report.error("set", "set: must be an object of {\"path\": value} overrides");
    } else {
      for (const auto& [path, value] : request.set_values.items())
        report.merge(apply_set_value(path, value, spec));
    }
  }
  // Rejected values were not applied, so `spec` holds in-range values: the cross-field rules can run too and
  // the client sees every violation at once.
  report.merge(validate(spec, limits));
  return report;
}

SpecReport request_from_json(const nlohmann::json& body, SpecRequest& request) {
  SpecReport report;
  request = SpecRequest{};
  if (!body.is_object()) {
    report.error("", "the request body must be a JSON object: a job spec or {preset, resolution, set, spec}");
    return report;
  }
  const bool request_form =
      body.contains("preset") || body.contains("resolution") || body.contains("set") || body.contains("spec");
  if (!request_form) {
    request.document = body;
    return report;
  }
  for (const auto& [key, value] : body.items()) {
    if (key == "preset" || key == "resolution") {
      if (!value.is_string()) {
        report.error(key, key + ": must be a string, not " + value.dump());
        continue;
      }
      (key == "preset" ? request.preset : request.resolution) = value.get<std::string>();
    } else if (key == "set") {
      request.set_values = value;
    } else if (key == "spec") {
      request.document = value;
    } else {
      report.error(key, key + ": unknown field of a job request (allowed: preset, resolution, set, spec)");
    }
  }
  return report;
}

}  // namespace grainflow::api
