#include "service_api.hpp"

#include <chrono>
#include <sstream>

#include "jobs/disk_space.hpp"
#include "routes/event_routes.hpp"
#include "routes/result_routes.hpp"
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

ServiceApi::ServiceApi(const ServerConfig& config, std::optional<JobServices> jobs, JobEvents* events)
    : config_(config), static_files_(config.dashboard_dir) {
  router_.add(http::verb::get, "/healthz", [](const Request& request, const PathParams&) {
    return json_response(request, http::status::ok, {{"status", "ok"}});
  });
  add_spec_routes(router_);
  add_static_routes(router_, static_files_);
  if (jobs) {
    add_job_routes(router_, *jobs);
    add_sweep_routes(router_, *jobs);
    add_result_routes(router_, *jobs);
    if (events) add_event_routes(router_, *jobs, *events);
    results_dir_ = jobs->layout.root() / "jobs";
  }
  // Prometheus text format: jobs by status from the index, busy workers, live throughput, HTTP counters.
  router_.add(http::verb::get, "/metrics", [this, jobs, events](const Request& request, const PathParams&) {
    std::ostringstream out;
    if (jobs) {
      out << "# HELP grainflow_jobs Jobs in the index, by status.\n# TYPE grainflow_jobs gauge\n";
      for (JobStatus s : {JobStatus::queued, JobStatus::running, JobStatus::succeeded, JobStatus::failed,
                          JobStatus::cancelled})
        out << "grainflow_jobs{status=\"" << to_string(s) << "\"} " << jobs->store.count(s) << "\n";
      JobFilter running;
      running.status = JobStatus::running;
      running.limit = 500;
      double throughput = 0.0;
      std::int64_t ranks_busy = 0;
      std::ostringstream imbalance;  // one line per running job on MPI ranks (its progress's `ranks`)
      for (const auto& j : jobs->store.list(running).jobs) {
        if (!j.progress.is_object()) continue;
        throughput += j.progress.value("particle_steps_per_s", 0.0);
        const auto r = j.progress.find("ranks");
        if (r == j.progress.end() || !r->is_object()) continue;
        ranks_busy += r->value("ranks", std::int64_t{0});
        if (r->contains("imbalance"))  // grains on ranks (the dam break's fluid boxes have none)
          imbalance << "grainflow_job_rank_imbalance{job=\"" << j.id << "\"} " << r->value("imbalance", 1.0)
                    << "\n";
      }
      out << "# HELP grainflow_particle_steps_per_second Sum over running jobs.\n"
          << "# TYPE grainflow_particle_steps_per_second gauge\ngrainflow_particle_steps_per_second "
          << throughput << "\n";
      out << "# HELP grainflow_ranks_busy MPI ranks of the running jobs on ranks.\n"
          << "# TYPE grainflow_ranks_busy gauge\ngrainflow_ranks_busy " << ranks_busy << "\n"
          << "# HELP grainflow_job_rank_imbalance Max over mean work of a running job's ranks, at its last "
             "migration.\n# TYPE grainflow_job_rank_imbalance gauge\n"
          << imbalance.str();
      out << "# HELP grainflow_workers_busy Workers running a job.\n# TYPE grainflow_workers_busy gauge\n"
          << "grainflow_workers_busy " << (jobs->pool ? jobs->pool->running() : 0) << "\n";
      out << "# HELP grainflow_disk_used_bytes Bytes of the result files under the data directory.\n"
          << "# TYPE grainflow_disk_used_bytes gauge\ngrainflow_disk_used_bytes "
          << directory_bytes(results_dir_)
          << "\n# HELP grainflow_disk_quota_bytes The --disk-quota-gb setting in bytes (0 = no quota).\n"
          << "# TYPE grainflow_disk_quota_bytes gauge\ngrainflow_disk_quota_bytes "
          << static_cast<std::uint64_t>(config_.disk_quota_gb * 1e9) << "\n";
    }
    if (events) {
      out << "# HELP grainflow_event_streams Open Server-Sent Events streams.\n"
          << "# TYPE grainflow_event_streams gauge\ngrainflow_event_streams " << events->open_streams()
          << "\n"
          << "# HELP grainflow_event_streams_dropped_total Event readers disconnected for falling behind.\n"
          << "# TYPE grainflow_event_streams_dropped_total counter\ngrainflow_event_streams_dropped_total "
          << events->dropped_streams() << "\n";
    }
    out << metrics_.exposition();
    Response r{http::status::ok, request.version()};
    r.set(http::field::server, "grainflowd");
    r.set(http::field::content_type, "text/plain; version=0.0.4");
    r.keep_alive(request.keep_alive());
    r.body() = out.str();
    r.prepare_payload();
    return r;
  });
}

bool ServiceApi::authorized(const Request& request) const {
  if (config_.token.empty()) return true;
  const auto header = request[http::field::authorization];
  const std::string_view value(header.data(), header.size());
  constexpr std::string_view scheme = "Bearer ";
  if (value.substr(0, scheme.size()) != scheme) return false;
  return secrets_equal(value.substr(scheme.size()), config_.token);
}

Reply ServiceApi::dispatch(const Request& request) const {
  Reply reply = serve(request);
  answer_head(request, reply);
  return reply;
}

Reply ServiceApi::serve(const Request& request) const {
  // One spelling per resource, before any policy looks at the path: "/api/v1/jobs/" or "//api/v1/jobs"
  // would otherwise route like /api/v1/jobs while the quota and token checks compare the exact text.
  const std::string_view path = request_path(request);
  if (const std::string problem = non_canonical_path(path); !problem.empty()) {
    Response r = error_response(request, http::status::bad_request, problem);
    metrics_.record(r.result_int(), 0.0);
    return {std::move(r), nullptr};
  }
  // The dashboard's files hold no data (the page asks for the token and sends it with its API calls).
  const bool public_path = path == "/healthz" || path == "/" || path.rfind("/assets/", 0) == 0;
  if (!public_path && !authorized(request)) {
    Response r = error_response(request, http::status::unauthorized,
                                "missing or wrong bearer token (send Authorization: Bearer <token>)");
    r.set(http::field::www_authenticate, "Bearer");
    metrics_.record(r.result_int(), 0.0);
    return {std::move(r), nullptr};
  }
  // A malformed query string is refused before anything reads a parameter (the router checks it too).
  if (const std::string error = query_error(request); !error.empty()) {
    Response r = error_response(request, http::status::bad_request, error);
    metrics_.record(r.result_int(), 0.0);
    return {std::move(r), nullptr};
  }
  // Disk space: new jobs and sweeps are refused while the result files take more than --disk-quota-gb
  // or the data directory's filesystem has less than --min-free-mb free. Reads go on.
  if (request.method() == http::verb::post && !results_dir_.empty() &&
      (path == "/api/v1/jobs" || path == "/api/v1/sweeps") && query_parameter(request, "dry_run") != "1") {
    std::string message;
    if (config_.disk_quota_gb > 0.0)
      message = quota_exceeded(directory_bytes(results_dir_), config_.disk_quota_gb);
    if (message.empty() && config_.min_free_mb > 0)
      if (const auto free = free_bytes(results_dir_)) message = low_space_message(*free, config_.min_free_mb);
    if (!message.empty()) {
      Response r = error_response(request, http::status::insufficient_storage, message);
      metrics_.record(r.result_int(), 0.0);
      return {std::move(r), nullptr};
    }
  }
  const auto start = std::chrono::steady_clock::now();
  Reply reply = router_.dispatch(request);
  metrics_.record(reply.response.result_int(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return reply;
}

}  // namespace grainflow::server
