#include "routes/spec_routes.hpp"

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/schema.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/api/validation.hpp"

namespace grainflow::server {
namespace {

using nlohmann::json;

bool is_json_content(const Request& request) {
  const auto type = request[http::field::content_type];
  const std::string_view value(type.data(), type.size());
  return value.substr(0, value.find(';')) == "application/json";
}

// Parses and validates a job request body; on success fills `spec` and `report`, else returns the response.
std::optional<Response> read_job_request(const Request& request, const api::ValidationLimits& limits,
                                         api::JobSpec& spec, api::SpecReport& report) {
  if (!is_json_content(request))
    return error_response(request, http::status::unsupported_media_type,
                          "the request body must be JSON (Content-Type: application/json)");
  json body;
  try {
    body = json::parse(request.body());
  } catch (const json::parse_error& e) {
    return error_response(request, http::status::bad_request,
                          std::string("the request body is not valid JSON: ") + e.what());
  }
  api::SpecRequest spec_request;
  report = api::request_from_json(body, spec_request);
  if (report.ok()) report.merge(api::build_spec(spec_request, spec, limits));
  if (!report.ok())
    return error_response(request, http::status::bad_request, "the job spec is invalid", report.to_json());
  return std::nullopt;
}

}  // namespace

void add_spec_routes(Router& router, const ServerConfig& config) {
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

  router.add(http::verb::post, "/api/v1/jobs", [&config](const Request& request, const PathParams&) {
    api::JobSpec spec;
    api::SpecReport report;
    if (auto failure = read_job_request(request, config.limits, spec, report)) return *failure;
    if (query_parameter(request, "dry_run") != "1")
      return error_response(request, http::status::not_implemented,
                            "this build of grainflowd validates and costs jobs but does not run them yet; "
                            "add ?dry_run=1");
    return json_response(request, http::status::ok,
                         {{"valid", true},
                          {"spec", api::to_json(spec)},
                          {"spec_hash", api::spec_hash(spec)},
                          {"estimate", api::to_json(api::estimate(spec))},
                          {"warnings", report.to_json()["warnings"]}});
  });
}

}  // namespace grainflow::server
