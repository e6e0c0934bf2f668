#include "grainflow/api/issues.hpp"

namespace grainflow::api {

void SpecReport::merge(const SpecReport& other) {
  errors.insert(errors.end(), other.errors.begin(), other.errors.end());
  warnings.insert(warnings.end(), other.warnings.begin(), other.warnings.end());
}

nlohmann::json SpecReport::to_json() const {
  auto list = [](const std::vector<FieldIssue>& issues) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& i : issues) out.push_back({{"field", i.field}, {"message", i.message}});
    return out;
  };
  return {{"errors", list(errors)}, {"warnings", list(warnings)}};
}

}  // namespace grainflow::api
