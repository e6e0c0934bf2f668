#include "routes/spec_routes.hpp"

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/schema.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/api/validation.hpp"

namespace grainflow::server {
namespace {

using nlohmann::json;

}  // namespace

void add_spec_routes(Router& router) {
  router.add(http::verb::get, "/api/v1/schema", [](const Request& request, const PathParams&) {
    return json_response(request, http::status::ok, api::job_schema());
  });

  router.add(http::verb::get, "/api/v1/presets", [](const Request& request, const PathParams&) {
    json list = json::array();
    for (const auto& p : api::preset_list()) {
      api::JobSpec spec;
      api::make_preset(p.name, spec);
      list.push_back({{"name", p.name},
                      {"description", p.doc},
                      {"spec", api::to_json(spec)},
                      {"estimate", api::to_json(api::estimate(spec))}});
    }
    return json_response(request, http::status::ok, {{"presets", list}});
  });
}

}  // namespace grainflow::server
