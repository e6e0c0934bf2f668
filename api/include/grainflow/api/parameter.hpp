#pragma once
// The runtime table of job parameters, built from job_parameters.def. Everything that needs to know the
// parameters (parsing, validation, the JSON Schema, CLI help, the dashboard form) reads this table.
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "grainflow/api/job_spec.hpp"

namespace grainflow::api {

enum class ParameterKind { Number, OptionalNumber, Integer, Boolean, Enum };
enum class Bounds { Closed, OpenMin, OpenMax, Open };

struct ParameterGroup {
  std::string_view name;
  std::string_view doc;
};

struct Parameter {
  std::string_view group;
  std::string_view name;
  std::string path;  // "group.name", the key of --set and of field errors
  ParameterKind kind;
  std::string_view unit;
  double min = 0.0;  // Number, OptionalNumber, Integer
  double max = 0.0;
  Bounds bounds = Bounds::Closed;
  std::vector<std::string> allowed;  // Enum
  bool physics = true;               // part of the spec hash
  std::string_view doc;
  nlohmann::json default_value;  // null for OptionalNumber
  std::function<nlohmann::json(const JobSpec&)> get;
  // Stores an already type- and range-checked value.
  std::function<void(JobSpec&, const nlohmann::json&)> set;

  // Human-readable allowed range or set, e.g. "(0, 10] m", "one of periodic, walls".
  std::string allowed_text() const;
  // Checks one JSON value against kind and range. Returns an empty string when valid, otherwise the reason
  // (without the path), e.g. "-1 m is outside the allowed range (0, 10] m".
  std::string check(const nlohmann::json& value) const;
  // Parses the text of a `--set path=text` override into a JSON value of this parameter's kind.
  // Returns false and a reason when the text is not of that kind.
  bool parse_text(std::string_view text, nlohmann::json& value, std::string& reason) const;
};

std::span<const Parameter> parameters();
std::span<const ParameterGroup> parameter_groups();
const Parameter* find_parameter(std::string_view path);

// Formats a value with its unit for messages ("0.02 m", "true", "\"walls\"").
std::string format_value(const nlohmann::json& value, std::string_view unit);

}  // namespace grainflow::api
