#pragma once
#include <optional>

// The HTTP API of grainflowd as a pure function: authentication, then the route table.
#include "config.hpp"
#include "http/router.hpp"
#include "metrics.hpp"
#include "routes/job_routes.hpp"

namespace grainflow::server {

class ServiceApi {
 public:
  // Without job services only /healthz, the schema and the presets are served.
  explicit ServiceApi(const ServerConfig& config, std::optional<JobServices> jobs = std::nullopt);
  // Routes capture this object: it is neither copied nor moved.
  ServiceApi(const ServiceApi&) = delete;
  ServiceApi& operator=(const ServiceApi&) = delete;
  Response handle(const Request& request) const;
  const Router& router() const { return router_; }

 private:
  bool authorized(const Request& request) const;

  const ServerConfig& config_;
  Router router_;
  mutable RequestMetrics metrics_;
};

// Constant-time comparison of two secrets (the time depends on the lengths only).
bool secrets_equal(std::string_view a, std::string_view b);

}  // namespace grainflow::server
