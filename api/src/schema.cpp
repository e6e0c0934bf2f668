#include "grainflow/api/schema.hpp"

#include "grainflow/api/parameter.hpp"
#include "grainflow/api/presets.hpp"

namespace grainflow::api {
namespace {

nlohmann::json parameter_schema(const Parameter& p) {
  nlohmann::json s;
  const bool open_min = p.bounds == Bounds::OpenMin || p.bounds == Bounds::Open;
  const bool open_max = p.bounds == Bounds::OpenMax || p.bounds == Bounds::Open;
  switch (p.kind) {
    case ParameterKind::Number:
    case ParameterKind::OptionalNumber:
      s["type"] =
          p.kind == ParameterKind::Number ? nlohmann::json("number") : nlohmann::json({"number", "null"});
      s[open_min ? "exclusiveMinimum" : "minimum"] = p.min;
      s[open_max ? "exclusiveMaximum" : "maximum"] = p.max;
      break;
    case ParameterKind::Integer:
      s["type"] = "integer";
      s["minimum"] = static_cast<std::int64_t>(p.min);
      s["maximum"] = static_cast<std::int64_t>(p.max);
      break;
    case ParameterKind::Boolean:
      s["type"] = "boolean";
      break;
    case ParameterKind::Enum:
      s["type"] = "string";
      s["enum"] = p.allowed;
      break;
  }
  s["default"] = p.default_value;
  s["description"] = std::string(p.doc);
  if (!p.unit.empty()) s["x-unit"] = std::string(p.unit);
  s["x-physics"] = p.physics;
  return s;
}

}  // namespace

nlohmann::json job_schema() {
  nlohmann::json schema;
  schema["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  schema["$id"] = "grainflow/job.schema.json";
  schema["title"] = "grainflow job specification";
  schema["description"] =
      "One granular-collapse job. Every field is optional; missing fields take the defaults shown (or the "
      "preset's values when the job is created from a preset). Generated from api/include/grainflow/api/"
      "job_parameters.def by `grainflow schema`; do not edit by hand.";
  schema["type"] = "object";
  schema["additionalProperties"] = false;
  nlohmann::json properties = nlohmann::json::object();
  for (const auto& g : parameter_groups()) {
    nlohmann::json group;
    group["type"] = "object";
    group["description"] = std::string(g.doc);
    group["additionalProperties"] = false;
    group["properties"] = nlohmann::json::object();
    properties[std::string(g.name)] = group;
  }
  for (const auto& p : parameters())
    properties[std::string(p.group)]["properties"][std::string(p.name)] = parameter_schema(p);
  schema["properties"] = properties;
  nlohmann::json presets = nlohmann::json::array();
  for (const auto& p : preset_list()) presets.push_back({{"name", p.name}, {"description", p.doc}});
  schema["x-presets"] = presets;
  return schema;
}

}  // namespace grainflow::api
