#include "service_api.hpp"

#include "routes/spec_routes.hpp"
#include "routes/sweep_routes.hpp"

namespace grainflow::server {

bool secrets_equal(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

ServiceApi::ServiceApi(const ServerConfig& config, std::optional<JobServices> jobs) : config_(config) {
  router_.add(http::verb::get, "/healthz", [](const Request& request, const PathParams&) {
    return json_response(request, http::status::ok, {{"status", "ok"}});
  });
  add_spec_routes(router_);
  if (jobs) {
    add_job_routes(router_, *jobs);
    add_sweep_routes(router_, *jobs);
  }
}

bool ServiceApi::authorized(const Request& request) const {
  if (config_.token.empty()) return true;
  const auto header = request[http::field::authorization];
  const std::string_view value(header.data(), header.size());
  constexpr std::string_view scheme = "Bearer ";
  if (value.substr(0, scheme.size()) != scheme) return false;
  return secrets_equal(value.substr(scheme.size()), config_.token);
}

Response ServiceApi::handle(const Request& request) const {
  if (request_path(request) != "/healthz" && !authorized(request)) {
    Response r = error_response(request, http::status::unauthorized,
                                "missing or wrong bearer token (send Authorization: Bearer <token>)");
    r.set(http::field::www_authenticate, "Bearer");
    return r;
  }
  return router_.handle(request);
}

}  // namespace grainflow::server
