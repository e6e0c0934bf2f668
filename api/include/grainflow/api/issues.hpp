#pragma once
// Field-level problems found in a job spec: errors reject it, warnings are risky but legal settings.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace grainflow::api {

struct FieldIssue {
  std::string field;    // dotted path, e.g. "grains.diameter" ("" for the document itself)
  std::string message;  // full sentence naming the value, the allowed range and why
};

struct SpecReport {
  std::vector<FieldIssue> errors;
  std::vector<FieldIssue> warnings;

  bool ok() const { return errors.empty(); }
  void error(std::string field, std::string message) {
    errors.push_back({std::move(field), std::move(message)});
  }
  void warn(std::string field, std::string message) {
    warnings.push_back({std::move(field), std::move(message)});
  }
  void merge(const SpecReport& other);
  // {"errors":[{"field":..,"message":..}],"warnings":[...]}
  nlohmann::json to_json() const;
};

}  // namespace grainflow::api
