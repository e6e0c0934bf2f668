#pragma once
// Reading and writing job specs: JSON documents, --set overrides, canonical form and its hash.
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "grainflow/api/issues.hpp"
#include "grainflow/api/job_spec.hpp"

namespace grainflow::api {

// Overlays a (possibly partial) spec document onto `spec`. Unknown fields, wrong types and values out of
// range are reported, all at once, with their dotted paths; valid fields are applied even when others fail.
SpecReport apply_json(const nlohmann::json& document, JobSpec& spec);

// Applies one `path=value` override (the CLI's --set, the API's "set" object uses apply_set_value).
SpecReport apply_set(std::string_view assignment, JobSpec& spec);
SpecReport apply_set_value(std::string_view path, const nlohmann::json& value, JobSpec& spec);

// Full document with every parameter, nested by group, keys sorted: the canonical form.
nlohmann::json to_json(const JobSpec& spec);

// The physics that determines the result: the canonical form without execution/output settings and without
// the groups the scenario does not use. Two specs with the same physics have the same hash.
nlohmann::json physics_json(const JobSpec& spec);

// SHA-256 (hex) of physics_json(spec).dump(): stable across runs, builds and platforms.
std::string spec_hash(const JobSpec& spec);

// Closest known field path to a misspelt one (edit distance <= 3), or "" when none is close.
std::string suggest_field(std::string_view path);

}  // namespace grainflow::api
