#include "routes/job_routes.hpp"

#include <charconv>
#include <fstream>
#include <sstream>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"
#include "routes/idempotency.hpp"

namespace grainflow::server {
namespace {

using nlohmann::json;

// Validates a job request body: {preset, resolution, set, spec} or a plain spec.
std::optional<Response> read_job_request(const Request& request, const json& body,
                                         const api::ValidationLimits& limits, api::JobSpec& spec,
                                         api::SpecReport& report) {
  api::SpecRequest spec_request;
  report = api::request_from_json(body, spec_request);
  if (report.ok()) report.merge(api::build_spec(spec_request, spec, limits));
  if (!report.ok())
    return error_response(request, http::status::bad_request, "the job spec is invalid", report.to_json());
  return std::nullopt;
}

json job_summary_json(const JobRecord& r) {
  json j = r.to_json();
  j.erase("spec");  // lists stay small; GET /jobs/{id} has the spec
  return j;
}

// A number from the query string, or an error naming the parameter.
std::optional<double> number_query(const Request& request, const std::string& name, std::string& error) {
  const std::string text = query_parameter(request, name);
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size())
    error = name + ": \"" + text + "\" is not a number";
  return value;
}

std::optional<Response> job_or_error(const Request& request, JobStore& store, const std::string& id,
                                     JobRecord& job) {
  if (!is_valid_job_id(id))
    return error_response(request, http::status::bad_request,
                          "\"" + id + "\" is not a job id (the form is j000123-0a1b2c3d)");
  auto found = store.get(id);
  if (!found) return error_response(request, http::status::not_found, "no job " + id);
  job = std::move(*found);
  return std::nullopt;
}

// 200 with an existing job instead of a new one: `flag` is "reused", "attached" or "replayed".
Response existing_job_response(const Request& request, const JobRecord& job, const char* flag) {
  json body = job_summary_json(job);
  body[flag] = true;
  Response r = json_response(request, http::status::ok, body);
  r.set(http::field::location, "/api/v1/jobs/" + job.id);
  if (std::string_view(flag) == "replayed") r.set(replayed_header, "true");
  return r;
}

// The answer to a request whose Idempotency-Key was used before: the first request's job, or 422.
Response replay_response(const Request& request, JobStore& store, const StoredKey& stored) {
  if (auto job = store.get(stored.created_id)) return existing_job_response(request, *job, "replayed");
  return key_reused_response(request, stored);
}

}  // namespace

void add_job_routes(Router& router, JobServices s) {
  router.add(http::verb::post, "/api/v1/jobs", [s](const Request& request, const PathParams&) {
    json body;
    if (auto failure = parse_json_body(request, body)) return *failure;
    const bool dry_run = query_parameter(request, "dry_run") == "1";
    IdempotencyCheck key;
    if (!dry_run) {
      key = check_idempotency(request, s.store, "jobs", body);
      if (key.refusal) return *key.refusal;
      if (key.replay) return replay_response(request, s.store, *key.replay);
    }
    api::JobSpec spec;
    api::SpecReport report;
    if (auto failure = read_job_request(request, body, s.config.limits, spec, report)) return *failure;
    const json preflight = run::preflight(spec);
    for (const auto& w : preflight["warnings"]) report.warn(w["field"], w["message"]);
    const std::string hash = api::spec_hash(spec);
    if (dry_run)
      return json_response(request, http::status::ok,
                           {{"valid", true},
                            {"spec", api::to_json(spec)},
                            {"spec_hash", hash},
                            {"estimate", preflight},
                            {"warnings", report.to_json()["warnings"]}});
    if (!preflight["runnable"].get<bool>())
      return error_response(request, http::status::unprocessable_entity,
                            preflight["unsupported"].front().get<std::string>());
    // The same physics finished, queued or running: that job, not a second run (unless ?force=1).
    if (query_parameter(request, "force") != "1") {
      std::optional<JobRecord> existing = s.store.find_succeeded(hash);
      const char* flag = "reused";
      if (!existing) {
        existing = s.store.find_active(hash);
        flag = "attached";
      }
      if (existing) {
        if (key.key) s.store.remember_key(*key.key, existing->id);
        return existing_job_response(request, *existing, flag);
      }
    }
    if (s.store.count(JobStatus::queued) >= s.config.max_queued)
      return error_response(
          request, http::status::too_many_requests,
          "the queue is full (" + std::to_string(s.config.max_queued) + " jobs); retry later");
    const auto e = api::estimate(spec);
    NewJob job{api::to_json(spec),
               hash,
               std::string(api::enum_name(spec.scenario.preset)),
               std::string(api::enum_name(spec.scenario.resolution)),
               e.aspect_ratio,
               spec.fluid.depth > 0.0,
               ""};
    JobRecord created;
    try {
      created = s.store.create(job, key.key ? &*key.key : nullptr);
    } catch (const std::exception&) {
      if (auto answer = key_race_answer(request, s.store, key, [&](const StoredKey& stored) {
            return replay_response(request, s.store, stored);
          }))
        return *answer;
      throw;
    }
    if (s.pool) s.pool->wake();
    Response r = json_response(request, http::status::created,
                               {{"id", created.id},
                                {"status", to_string(created.status)},
                                {"spec_hash", hash},
                                {"warnings", report.to_json()["warnings"]}});
    r.set(http::field::location, "/api/v1/jobs/" + created.id);
    return r;
  });

  router.add(http::verb::get, "/api/v1/jobs", [s](const Request& request, const PathParams&) {
    JobFilter f;
    std::string error;
    if (const auto status = query_parameter(request, "status"); !status.empty()) {
      f.status = parse_job_status(status);
      if (!f.status)
        error = "status: \"" + status + "\" is not one of queued, running, succeeded, failed, cancelled";
    }
    f.preset = query_parameter(request, "preset");
    f.sweep_id = query_parameter(request, "sweep");
    f.min_aspect_ratio = number_query(request, "min_aspect_ratio", error);
    f.max_aspect_ratio = number_query(request, "max_aspect_ratio", error);
    f.created_after = number_query(request, "created_after", error);
    f.created_before = number_query(request, "created_before", error);
    if (const auto sub = query_parameter(request, "submerged"); !sub.empty()) {
      if (sub != "true" && sub != "false") error = "submerged: \"" + sub + "\" is not true or false";
      f.submerged = sub == "true";
    }
    const auto limit = number_query(request, "limit", error);
    const auto offset = number_query(request, "offset", error);
    if (limit && (*limit < 1 || *limit > 500)) error = "limit: must be in [1, 500]";
    if (offset && *offset < 0) error = "offset: must be >= 0";
    if (!error.empty()) return error_response(request, http::status::bad_request, error);
    if (limit) f.limit = static_cast<std::int64_t>(*limit);
    if (offset) f.offset = static_cast<std::int64_t>(*offset);
    const auto page = s.store.list(f);
    json jobs = json::array();
    for (const auto& j : page.jobs) jobs.push_back(job_summary_json(j));
    return json_response(request, http::status::ok,
                         {{"jobs", jobs}, {"total", page.total}, {"limit", f.limit}, {"offset", f.offset}});
  });

  router.add(http::verb::get, "/api/v1/jobs/{id}", [s](const Request& request, const PathParams& p) {
    JobRecord job;
    if (auto failure = job_or_error(request, s.store, p.at("id"), job)) return *failure;
    json body = job.to_json();
    api::JobSpec spec;
    if (api::apply_json(job.spec, spec).ok()) body["preflight"] = run::preflight(spec);
    return json_response(request, http::status::ok, body);
  });

  router.add(http::verb::post, "/api/v1/jobs/{id}/cancel", [s](const Request& request, const PathParams& p) {
    JobRecord job;
    if (auto failure = job_or_error(request, s.store, p.at("id"), job)) return *failure;
    if (is_finished(job.status))
      return error_response(request, http::status::conflict,
                            "job " + job.id + " already " + to_string(job.status));
    s.store.request_cancel(job.id);
    if (s.pool) s.pool->cancel(job.id);
    // A queued job may hold the checkpoints of an interrupted run: a cancelled job is never resumed.
    // (A running job's worker removes them when it stops.)
    const auto now = s.store.get(job.id);
    if (now && now->status == JobStatus::cancelled) {
      std::error_code ignored;
      std::filesystem::remove_all(s.layout.checkpoint_dir(job.id), ignored);
    }
    return json_response(request, http::status::accepted, now ? now->to_json() : job.to_json());
  });

  router.add(http::verb::get, "/api/v1/jobs/{id}/series", [s](const Request& request, const PathParams& p) {
    JobRecord job;
    if (auto failure = job_or_error(request, s.store, p.at("id"), job)) return *failure;
    if (job.result_path.empty())
      return error_response(request, http::status::conflict,
                            "job " + job.id + " has no result yet (" + to_string(job.status) + ")");
    io::ResultReader reader(s.layout.result_file(job.id));
    json series = json::object(), units = json::object();
    for (const auto& name : reader.series_names()) {
      series[name] = reader.series(name);
      units[name] = reader.series_units(name);
    }
    return json_response(request, http::status::ok, {{"id", job.id}, {"series", series}, {"units", units}});
  });
  // GET /api/v1/jobs/{id}/result.h5 (with Range) is in routes/result_routes.cpp.
}

}  // namespace grainflow::server
