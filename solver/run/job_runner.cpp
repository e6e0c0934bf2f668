#include "grainflow/solver/run/job_runner.hpp"

#include <sstream>

#include <stdexcept>
#include <vector>

#include "dem_case.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/spec_io.hpp"
#include "run_loop.hpp"

namespace grainflow::run {

nlohmann::json Progress::to_json() const {
  return {{"phase", phase},
          {"fraction", fraction},
          {"t", t},
          {"T", T},
          {"wall_s", wall_s},
          {"eta_s", eta_s},
          {"particle_steps_per_s", particle_steps_per_s},
          {"packing", packing},
          {"ranks", ranks}};
}

nlohmann::json RunSummary::to_json() const {
  return {{"status", status},
          {"grains", grains},
          {"phi0_achieved", phi0_achieved},
          {"phi0_spread", phi0_spread},
          {"phi0_min", phi0_min},
          {"phi0_max", phi0_max},
          {"fill_friction", fill_friction},
          {"fill_rolling_friction", fill_rolling_friction},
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
          {"ranks", ranks.ranks},
          {"rank_grid", {ranks.px, ranks.py}},
          {"migrations", ranks.migrations},
          {"worst_imbalance", ranks.worst_imbalance},
          {"worst_imbalance_T", ranks.worst_imbalance_T},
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
  // What the solver knows and the spec's own checks do not: the solid fractions the calibrated fill reaches
  // (dem::fill_friction_for, docs/dem.md "Packing"). An explicit column.fill_friction is the user's choice.
  nlohmann::json warnings = nlohmann::json::array();
  if (spec.scenario.kind == api::scenario_kind::collapse && !spec.column.fill_friction) {
    const dem::PhiRange reach = dem::reachable_phi_range();
    const double phi0 = spec.column.phi0;
    if (phi0 < reach.min - 0.01 || phi0 > reach.max + 0.01) {
      std::ostringstream m;
      m << "column.phi0: " << phi0 << " is outside what the calibrated fill reaches, " << reach.min << " to "
        << reach.max
        << " (+- 0.01; equal grains in a periodic slab); the packing stops near the closer end and "
        << "the result reports the phi0 it reached (phi0_achieved), or set column.fill_friction";
      warnings.push_back({{"field", "column.phi0"}, {"message", m.str()}});
    }
  }
  out["warnings"] = warnings;
  return out;
}

RunSummary run_job(const api::JobSpec& spec, const RunOptions& options) {
  check_supported(spec);
  // One loop for every scenario (run_loop.hpp): the collapse (dry or CFD-DEM), the settling grain (CFD-DEM)
  // and the grain-free dam break.
  MakeScenario make = make_collapse;
  if (spec.scenario.kind == api::scenario_kind::settling) make = make_settling;
  if (spec.scenario.kind == api::scenario_kind::dam_break) make = make_dam_break;
  return run_scenario(spec, options, make);
}

}  // namespace grainflow::run
