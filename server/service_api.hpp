#pragma once
#include <optional>

// The HTTP API of grainflowd as a pure function: authentication, then the route table.
#include "config.hpp"
#include "http/router.hpp"
#include "jobs/job_events.hpp"
#include "metrics.hpp"
#include "routes/job_routes.hpp"
#include "routes/static_routes.hpp"

namespace grainflow::server {

class ServiceApi {
 public:
  // Without job services only /healthz, the schema and the presets are served.
  // With `events`, the Server-Sent Events routes are served from that bus (the daemon attaches it to the
  // store).
  explicit ServiceApi(const ServerConfig& config, std::optional<JobServices> jobs = std::nullopt,
                      JobEvents* events = nullptr);
  // Routes capture this object: it is neither copied nor moved.
  ServiceApi(const ServiceApi&) = delete;
  ServiceApi& operator=(const ServiceApi&) = delete;
  // A streaming route's stream is dropped here (its headers are answered): for route tests.
  Response handle(const Request& request) const { return dispatch(request).response; }
  // What the HTTP server calls: the response, or the head and stream of an event stream.
  Reply dispatch(const Request& request) const;
  const Router& router() const { return router_; }

 private:
  bool authorized(const Request& request) const;
  Reply serve(const Request& request) const;  // dispatch() before answer_head()

  const ServerConfig& config_;
  StaticFiles static_files_;  // the dashboard, listed once at start-up
  Router router_;
  mutable RequestMetrics metrics_;
  std::filesystem::path results_dir_;  // <data-dir>/jobs (disk quota), "" without job services
};

// Constant-time comparison of two secrets (the time depends on the lengths only).
bool secrets_equal(std::string_view a, std::string_view b);

}  // namespace grainflow::server
