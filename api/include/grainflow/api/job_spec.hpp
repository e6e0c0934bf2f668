#pragma once
// JobSpec: the typed form of one collapse job, generated from job_parameters.def (one declaration per
// parameter; enumerated parameters are the enums of job_enums.hpp). Parsing, validation, canonical JSON and
// the hash live in spec_io.hpp / validation.hpp.
#include <cstdint>
#include <optional>
#include <string>

#include "grainflow/api/job_enums.hpp"

namespace grainflow::api {

struct JobSpec {
#define GF_GROUP(group, doc) struct group##_group {
#define GF_END_GROUP(group)                              \
  bool operator==(const group##_group&) const = default; \
  }                                                      \
  group;
#define GF_NUMBER(group, name, unit, def, min, max, bounds, physics, doc) double name = def;
#define GF_OPTIONAL_NUMBER(group, name, unit, min, max, bounds, physics, doc) std::optional<double> name;
#define GF_INTEGER(group, name, unit, def, min, max, physics, doc) std::int64_t name = def;
#define GF_BOOL(group, name, def, physics, doc) bool name = def;
#define GF_ENUM(group, name, def, allowed, physics, doc) group##_##name name = group##_##name::def;
#include "grainflow/api/job_parameters.def"
#undef GF_GROUP
#undef GF_END_GROUP
#undef GF_NUMBER
#undef GF_OPTIONAL_NUMBER
#undef GF_INTEGER
#undef GF_BOOL
#undef GF_ENUM

  bool operator==(const JobSpec&) const = default;
};

}  // namespace grainflow::api
