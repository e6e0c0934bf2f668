#pragma once
// Routes about job specs that need no solver: the schema, the presets, and validation with the
// pre-flight estimate (POST /api/v1/jobs?dry_run=1).
#include "config.hpp"
#include "http/router.hpp"

namespace grainflow::server {

void add_spec_routes(Router& router, const ServerConfig& config);

}  // namespace grainflow::server
