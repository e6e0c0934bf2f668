#pragma once
// Routes about job specs that need no solver: the schema and the presets.
#include "http/router.hpp"

namespace grainflow::server {

void add_spec_routes(Router& router);

}  // namespace grainflow::server
