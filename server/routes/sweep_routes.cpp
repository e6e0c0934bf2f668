#include "routes/sweep_routes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/parameter.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/api/sweep_fit.hpp"
#include "grainflow/solver/run/job_runner.hpp"
#include "routes/idempotency.hpp"

namespace grainflow::server {
namespace {

using nlohmann::json;

constexpr std::size_t max_sweep_jobs = 200;

struct SweepPlan {
  json request;  // normalised
  std::vector<api::JobSpec> specs;
  std::vector<double> ratios;
  std::vector<std::int64_t> seeds;
};

// Reads {preset, resolution, set, aspect_ratios | {from, to, count}, keep, seeds} and builds every spec.
api::SpecReport plan_sweep(const json& body, const api::ValidationLimits& limits, SweepPlan& plan) {
  api::SpecReport report;
  if (!body.is_object()) {
    report.error("", "the sweep must be a JSON object {preset, resolution, set, aspect_ratios, keep, seeds}");
    return report;
  }
  for (const auto& [key, value] : body.items())
    if (key != "preset" && key != "resolution" && key != "set" && key != "aspect_ratios" && key != "keep" &&
        key != "seeds")
      report.error(
          key,
          key + ": unknown field of a sweep (allowed: preset, resolution, set, aspect_ratios, keep, seeds)");
  // Every field is type-checked before it is read: a wrong type is the client's fault (400 naming it).
  auto type_error = [&report](const std::string& field, const char* expected, const json& got) {
    report.error(field, field + ": must be " + expected + " (got " + got.type_name() + ")");
  };
  auto string_field = [&](const char* field, const char* fallback) {
    const auto it = body.find(field);
    if (it == body.end()) return std::string(fallback);
    if (!it->is_string()) {
      type_error(field, "a string", *it);
      return std::string(fallback);
    }
    return it->get<std::string>();
  };
  api::SpecRequest base;
  const bool has_preset = body.contains("preset");
  base.preset = string_field("preset", "");
  if (base.preset.empty() && (!has_preset || body["preset"].is_string()))
    report.error("preset",
                 "preset: a sweep needs a base preset (D1, D2, S1, S2, S1-loose, S1-dense or D1-loose)");
  base.resolution = string_field("resolution", "paper");
  base.set_values = json();
  if (const auto set = body.find("set"); set != body.end() && !set->is_null()) {
    if (set->is_object())
      base.set_values = *set;
    else
      type_error("set", "an object {\"path\": value}", *set);
  }
  const bool keep_typed = !body.contains("keep") || body["keep"].is_string();
  const std::string keep = string_field("keep", "volume");
  if (keep_typed && keep != "volume" && keep != "l0")
    report.error("keep", "keep: \"" + keep + "\" is not one of volume, l0");
  std::int64_t seeds = 1;
  if (const auto it = body.find("seeds"); it != body.end()) {
    if (!it->is_number_integer()) {
      type_error("seeds", "an integer", *it);
    } else {
      seeds = it->get<std::int64_t>();
      if (seeds < 1 || seeds > 20)
        report.error("seeds", "seeds: " + std::to_string(seeds) + " is outside [1, 20]");
    }
  }

  std::vector<double> ratios;
  const json& a = body.contains("aspect_ratios") ? body["aspect_ratios"] : json();
  bool range_typed = a.is_object();
  if (a.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (key != "from" && key != "to" && key != "count") {
        report.error("aspect_ratios." + key,
                     "aspect_ratios." + key + ": unknown field of a range (allowed: from, to, count)");
        range_typed = false;
      } else if (key == "count" ? !value.is_number_integer() : !value.is_number()) {
        type_error("aspect_ratios." + key, key == "count" ? "an integer" : "a number", value);
        range_typed = false;
      }
    }
  }
  if (a.is_array()) {
    for (const auto& v : a) {
      if (!v.is_number() || !(v.get<double>() > 0.0) || v.get<double>() > 50.0)
        report.error("aspect_ratios", "aspect_ratios: " + v.dump() + " is not a ratio in (0, 50]");
      else
        ratios.push_back(v.get<double>());
    }
  } else if (a.is_object()) {
    if (!range_typed) return report;
    const double from = a.value("from", 0.0), to = a.value("to", 0.0);
    const std::int64_t count = a.value("count", std::int64_t{0});
    if (!(from > 0.0) || !(to >= from) || to > 50.0 || count < 1 || count > 100)
      report.error("aspect_ratios",
                   "aspect_ratios: a range needs 0 < from <= to <= 50 and 1 <= count <= 100");
    else
      for (std::int64_t i = 0; i < count; ++i)
        ratios.push_back(
            count == 1 ? from : from + (to - from) * static_cast<double>(i) / static_cast<double>(count - 1));
  } else {
    report.error("aspect_ratios", "aspect_ratios: give a list [0.5, 1, 2] or a range {from, to, count}");
  }
  if (ratios.empty() && report.ok()) report.error("aspect_ratios", "aspect_ratios: the sweep has no ratio");
  if (ratios.size() * static_cast<std::size_t>(std::max<std::int64_t>(seeds, 1)) > max_sweep_jobs)
    report.error("aspect_ratios", "aspect_ratios: the sweep would create more than " +
                                      std::to_string(max_sweep_jobs) + " jobs");
  if (!report.ok()) return report;

  api::JobSpec base_spec;
  report.merge(api::build_spec(base, base_spec, limits));
  if (!report.ok()) return report;
  if (base_spec.scenario.kind != api::scenario_kind::collapse) {
    report.error("preset",
                 "preset: a sweep varies the column's aspect ratio; " + base.preset + " has no column");
    return report;
  }
  const double area = base_spec.column.l0 * base_spec.column.h0;
  for (std::size_t i = 0; i < ratios.size(); ++i) {
    const double ratio = ratios[i];
    for (std::int64_t seed = 1; seed <= seeds; ++seed) {
      api::JobSpec spec = base_spec;
      // keep volume: l0 h0 = A (the paper's cases differ by ~1%); keep l0: h0 = a l0.
      spec.column.l0 = keep == "volume" ? std::sqrt(area / ratio) : base_spec.column.l0;
      spec.column.h0 = keep == "volume" ? std::sqrt(area * ratio) : ratio * base_spec.column.l0;
      spec.numerics.seed = base_spec.numerics.seed + seed - 1;
      spec.scenario.preset = base_spec.scenario.preset;
      auto r = api::validate(spec, limits);
      const std::string where =
          "aspect_ratios[" + std::to_string(i) + "] (a = " + api::format_value(ratio, "") + ")";
      for (auto& e : r.errors) report.error(e.field, where + ": " + e.message);
      for (auto& w : r.warnings) report.warn(w.field, where + ": " + w.message);
      plan.specs.push_back(spec);
      plan.ratios.push_back(ratio);
      plan.seeds.push_back(spec.numerics.seed);
    }
  }
  plan.request = {{"preset", base.preset},  {"resolution", base.resolution},
                  {"set", base.set_values}, {"aspect_ratios", ratios},
                  {"keep", keep},           {"seeds", seeds}};
  return report;
}

// The given break points of GET /api/v1/sweeps/{id}?break_runout=&break_height=&break_T_stop= (each a ratio
// in (0, 50]; absent = chosen by the data). Adds a field error for each bad one.
api::SweepBreaks sweep_breaks(const Request& request, api::SpecReport& report) {
  api::SweepBreaks breaks;
  const std::pair<const char*, std::optional<double>*> fields[] = {
      {"break_runout", &breaks.runout}, {"break_height", &breaks.height}, {"break_T_stop", &breaks.T_stop}};
  for (const auto& [name, slot] : fields) {
    const std::string text = query_parameter(request, name);
    if (text.empty()) continue;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || !std::isfinite(v) || !(v > 0.0) || v > 50.0)
      report.error(name,
                   std::string(name) + ": \"" + text +
                       "\" is not an aspect ratio in (0, 50] (the break point of the fit; leave it out to "
                       "let the data choose it)");
    else
      *slot = v;
  }
  return breaks;
}

// A summary number, or nullopt when the run has none.
std::optional<double> summary_number(const json& summary, const char* key) {
  if (!summary.is_object() || !summary.contains(key) || !summary[key].is_number()) return std::nullopt;
  return summary[key].get<double>();
}

// The answer to a request whose Idempotency-Key was used before: the first request's sweep, or 422.
Response replay_response(const Request& request, const JobStore& store, const StoredKey& stored) {
  if (!store.get_sweep(stored.created_id)) return key_reused_response(request, stored);
  JobFilter f;
  f.sweep_id = stored.created_id;
  f.limit = 500;
  auto page = store.list(f);
  std::sort(page.jobs.begin(), page.jobs.end(),
            [](const JobRecord& a, const JobRecord& b) { return a.seq < b.seq; });
  json ids = json::array();
  for (const auto& j : page.jobs) ids.push_back(j.id);
  Response r = json_response(request, http::status::ok,
                             {{"id", stored.created_id}, {"jobs", ids}, {"replayed", true}});
  r.set(http::field::location, "/api/v1/sweeps/" + stored.created_id);
  r.set(replayed_header, "true");
  return r;
}

}  // namespace

void add_sweep_routes(Router& router, JobServices s) {
  router.add(http::verb::post, "/api/v1/sweeps", [s](const Request& request, const PathParams&) {
    json body;
    if (auto failure = parse_json_body(request, body)) return *failure;
    IdempotencyCheck key;
    if (query_parameter(request, "dry_run") != "1") {
      key = check_idempotency(request, s.store, "sweeps", body);
      if (key.refusal) return *key.refusal;
      if (key.replay) return replay_response(request, s.store, *key.replay);
    }
    SweepPlan plan;
    const auto report = plan_sweep(body, s.config.limits, plan);
    if (!report.ok())
      return error_response(request, http::status::bad_request, "the sweep is invalid", report.to_json());
    json jobs = json::array();
    for (std::size_t i = 0; i < plan.specs.size(); ++i) {
      const auto pre = run::preflight(plan.specs[i]);
      jobs.push_back({{"aspect_ratio", plan.ratios[i]},
                      {"seed", plan.seeds[i]},
                      {"l0", plan.specs[i].column.l0},
                      {"h0", plan.specs[i].column.h0},
                      {"spec_hash", api::spec_hash(plan.specs[i])},
                      {"estimate", pre}});
      if (!pre["runnable"].get<bool>() && query_parameter(request, "dry_run") != "1")
        return error_response(request, http::status::unprocessable_entity,
                              pre["unsupported"].front().get<std::string>());
    }
    if (query_parameter(request, "dry_run") == "1")
      return json_response(request, http::status::ok,
                           {{"valid", true},
                            {"request", plan.request},
                            {"jobs", jobs},
                            {"warnings", report.to_json()["warnings"]}});
    if (s.store.count(JobStatus::queued) + static_cast<std::int64_t>(plan.specs.size()) > s.config.max_queued)
      return error_response(request, http::status::too_many_requests,
                            "the queue cannot take " + std::to_string(plan.specs.size()) +
                                " more jobs (limit " + std::to_string(s.config.max_queued) + ")");
    std::vector<NewJob> new_jobs;
    for (std::size_t i = 0; i < plan.specs.size(); ++i) {
      const auto& spec = plan.specs[i];
      // The requested ratio, not h0/l0 recomputed (which differs in the last bits).
      new_jobs.push_back(NewJob{
          api::to_json(spec), api::spec_hash(spec), std::string(api::enum_name(spec.scenario.preset)),
          std::string(api::enum_name(spec.scenario.resolution)), plan.ratios[i], spec.fluid.depth > 0.0, ""});
    }
    std::vector<JobRecord> created;
    SweepRecord sweep;
    try {
      sweep = s.store.create_sweep(plan.request, std::move(new_jobs), created, key.key ? &*key.key : nullptr);
    } catch (const std::exception&) {
      if (auto answer = key_race_answer(request, s.store, key, [&](const StoredKey& stored) {
            return replay_response(request, s.store, stored);
          }))
        return *answer;
      throw;
    }
    if (s.pool) s.pool->wake();
    json ids = json::array();
    for (const auto& j : created) ids.push_back(j.id);
    Response r = json_response(request, http::status::created, {{"id", sweep.id}, {"jobs", ids}});
    r.set(http::field::location, "/api/v1/sweeps/" + sweep.id);
    return r;
  });

  router.add(http::verb::get, "/api/v1/sweeps/{id}", [s](const Request& request, const PathParams& p) {
    const std::string& id = p.at("id");
    if (!is_valid_sweep_id(id))
      return error_response(request, http::status::bad_request,
                            "\"" + id + "\" is not a sweep id (s000123-0a1b2c3d)");
    api::SpecReport query_report;
    const api::SweepBreaks breaks = sweep_breaks(request, query_report);
    if (!query_report.ok())
      return error_response(request, http::status::bad_request, "bad query parameter",
                            query_report.to_json());
    const auto sweep = s.store.get_sweep(id);
    if (!sweep) return error_response(request, http::status::not_found, "no sweep " + id);
    JobFilter f;
    f.sweep_id = id;
    f.limit = 500;
    auto page = s.store.list(f);
    std::sort(page.jobs.begin(), page.jobs.end(),
              [](const JobRecord& a, const JobRecord& b) { return a.seq < b.seq; });
    json table = json::array(), jobs = json::array();
    std::vector<api::SweepRun> runs;
    std::size_t done = 0;
    for (const auto& j : page.jobs) {
      json row = {{"job", j.id},
                  {"status", to_string(j.status)},
                  {"aspect_ratio", j.aspect_ratio},
                  {"seed", j.spec["numerics"]["seed"]}};
      for (const char* key : {"final_runout_over_l0", "final_runout_over_h0", "final_max_height", "T_at_rest",
                              "final_runout_deposit_over_l0", "final_runout_x99_over_l0", "T_stop"})
        row[key] = j.summary.is_object() && j.summary.contains(key) ? j.summary[key] : json();
      // H_inf / L0 from the final maximum height and the run's l0.
      const auto height = summary_number(j.summary, "final_max_height");
      const double l0 = j.spec.contains("column") ? j.spec["column"].value("l0", 0.0) : 0.0;
      row["height_over_l0"] = height && l0 > 0.0 ? json(*height / l0) : json();
      if (j.status == JobStatus::succeeded) {
        api::SweepRun run;
        run.a = j.aspect_ratio;
        run.seed = j.spec["numerics"].value("seed", std::int64_t{0});
        run.runout_over_l0 = summary_number(j.summary, "final_runout_deposit_over_l0");
        if (height && l0 > 0.0) run.height_over_l0 = *height / l0;
        run.T_stop = summary_number(j.summary, "T_stop");
        runs.push_back(run);
      }
      table.push_back(row);
      json brief = j.to_json();
      brief.erase("spec");
      jobs.push_back(brief);
      if (is_finished(j.status)) ++done;
    }
    return json_response(request, http::status::ok,
                         {{"id", sweep->id},
                          {"created_at", sweep->created_at},
                          {"request", sweep->request},
                          {"finished", done},
                          {"total", page.jobs.size()},
                          {"table", table},
                          {"analysis", api::sweep_analysis(runs, breaks)},
                          {"jobs", jobs}});
  });
}

}  // namespace grainflow::server
