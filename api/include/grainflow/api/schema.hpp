#pragma once
// JSON Schema (draft 2020-12) of the job specification, generated from the parameter table.
#include <nlohmann/json.hpp>

namespace grainflow::api {

nlohmann::json job_schema();

}  // namespace grainflow::api
