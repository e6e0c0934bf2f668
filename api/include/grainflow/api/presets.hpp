#pragma once
// Presets for the paper's cases (Table 1) and the verification cases, and the resolution scaling.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "grainflow/api/issues.hpp"
#include "grainflow/api/job_spec.hpp"
#include "grainflow/api/validation.hpp"

namespace grainflow::api {

struct PresetInfo {
  std::string_view name;
  std::string_view doc;
};

std::span<const PresetInfo> preset_list();

// The preset at the paper's own resolution. Returns false for an unknown name.
bool make_preset(std::string_view name, JobSpec& spec);

// Scales a spec to a resolution: paper (unchanged), coarse (grain size x3), tiny (<= 2000 grains, short run).
// Cell size, slab width (5 d) and an explicit DEM step scale with d. See presets.cpp for what each changes.
SpecReport apply_resolution(std::string_view resolution, JobSpec& spec);

// What a client asks for: a preset (or none), a resolution, a spec document overlay and --set overrides.
struct SpecRequest {
  std::string preset;  // "" = defaults
  std::string resolution = "paper";
  nlohmann::json document;               // null or a (partial) spec object
  std::vector<std::string> assignments;  // "path=value" texts
  nlohmann::json set_values;             // null or {"path": value, ...}
};

// preset -> resolution -> document overlay -> overrides; then validation. `spec` is usable iff report.ok().
SpecReport build_spec(const SpecRequest& request, JobSpec& spec, const ValidationLimits& limits = {});

// Parses the API's request form {preset, resolution, set:{...}} or a plain spec document.
SpecReport request_from_json(const nlohmann::json& body, SpecRequest& request);

}  // namespace grainflow::api
