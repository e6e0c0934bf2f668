// The API as a pure function: routes, validation errors, authentication.
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "grainflow/api/schema.hpp"
#include "jobs/disk_space.hpp"
#include "service_api.hpp"

namespace grainflow::server {
namespace {

using nlohmann::json;

// A store and data directory of its own, with no workers: jobs stay queued.
struct Fixture {
  Fixture()
      : dir(std::filesystem::temp_directory_path() /
            ("grainflow-api-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name())),
        layout((std::filesystem::remove_all(dir), dir), ""),
        store(layout.index()),
        api(config, JobServices{config, store, layout, nullptr}, &events) {}
  ~Fixture() { std::filesystem::remove_all(dir); }
  ServerConfig config;
  std::filesystem::path dir;
  DataLayout layout;
  JobStore store;
  JobEvents events;
  ServiceApi api;
};

Request post_json(const std::string& target, const std::string& body) {
  Request r{http::verb::post, target, 11};
  r.set(http::field::content_type, "application/json");
  r.body() = body;
  r.prepare_payload();
  return r;
}

TEST(ServiceApi, HealthSchemaAndPresets) {
  ServerConfig config;
  ServiceApi api(config);
  EXPECT_EQ(api.handle(Request{http::verb::get, "/healthz", 11}).result(), http::status::ok);
  const auto schema = api.handle(Request{http::verb::get, "/api/v1/schema", 11});
  EXPECT_EQ(json::parse(schema.body()), api::job_schema());
  EXPECT_EQ(schema[http::field::content_type], "application/json");
  const auto presets = json::parse(api.handle(Request{http::verb::get, "/api/v1/presets", 11}).body());
  // D1, D2, S1, S2, S1-loose, S1-dense, D1-loose, settling, dam_break
  EXPECT_EQ(presets["presets"].size(), 9u);
}

TEST(ServiceApi, DryRunValidatesAndEstimates) {
  Fixture f;
  auto& api = f.api;
  const auto r = api.handle(post_json("/api/v1/jobs?dry_run=1", R"({"preset": "D2", "resolution": "tiny"})"));
  ASSERT_EQ(r.result(), http::status::ok) << r.body();
  const auto body = json::parse(r.body());
  EXPECT_EQ(body["spec"]["column"]["h0"], 0.084);
  EXPECT_EQ(body["spec_hash"].get<std::string>().size(), 64u);
  EXPECT_LE(body["estimate"]["grains"].get<int>(), 2000);
}

// The solver's pre-flight warnings reach the reply: a packing target outside the calibrated fill's range.
TEST(ServiceApi, DryRunWarnsOfAPackingTargetTheFillCannotReach) {
  Fixture f;
  const auto r = f.api.handle(post_json(
      "/api/v1/jobs?dry_run=1", R"({"preset": "D1", "resolution": "tiny", "set": {"column.phi0": 0.52}})"));
  ASSERT_EQ(r.result(), http::status::ok) << r.body();
  const auto body = json::parse(r.body());
  bool named = false;
  for (const auto& w : body["warnings"])
    named = named || (w["field"] == "column.phi0" &&
                      w["message"].get<std::string>().find("calibrated fill") != std::string::npos);
  EXPECT_TRUE(named) << body["warnings"].dump();
}

TEST(ServiceApi, InvalidSpecIs400WithEveryFieldError) {
  Fixture f;
  auto& api = f.api;
  const auto r = api.handle(post_json(
      "/api/v1/jobs?dry_run=1", R"({"preset": "S1", "set": {"fluid.depth": 0.01, "grains.diamter": 1}})"));
  EXPECT_EQ(r.result(), http::status::bad_request);
  const auto body = json::parse(r.body());
  ASSERT_EQ(body["errors"].size(), 2u) << r.body();
  EXPECT_EQ(body["errors"][0]["field"], "grains.diamter");
  EXPECT_EQ(body["errors"][1]["field"], "fluid.depth");
}

TEST(ServiceApi, ServiceLimitsApply) {
  Fixture f;
  f.config.limits.max_grains = 1000;
  auto& api = f.api;
  const auto r = api.handle(post_json("/api/v1/jobs?dry_run=1", R"({"preset": "D1", "resolution": "tiny"})"));
  EXPECT_EQ(r.result(), http::status::bad_request);
  EXPECT_NE(r.body().find("more than the limit of 1000"), std::string::npos) << r.body();
}

TEST(ServiceApi, MalformedJsonAndWrongContentType) {
  Fixture f;
  auto& api = f.api;
  const auto broken = api.handle(post_json("/api/v1/jobs?dry_run=1", R"({"preset": )"));
  EXPECT_EQ(broken.result(), http::status::bad_request);
  EXPECT_NE(broken.body().find("not valid JSON"), std::string::npos);
  Request text{http::verb::post, "/api/v1/jobs?dry_run=1", 11};
  text.set(http::field::content_type, "text/plain");
  text.body() = "{}";
  EXPECT_EQ(api.handle(text).result(), http::status::unsupported_media_type);
}

TEST(ServiceApi, SubmitQueuesListsGetsAndCancels) {
  Fixture f;
  const auto created = f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D1", "resolution": "tiny"})"));
  ASSERT_EQ(created.result(), http::status::created) << created.body();
  const auto id = json::parse(created.body())["id"].get<std::string>();
  EXPECT_EQ(created[http::field::location], "/api/v1/jobs/" + id);
  const auto job = f.api.handle(Request{http::verb::get, "/api/v1/jobs/" + id, 11});
  ASSERT_EQ(job.result(), http::status::ok);
  const auto body = json::parse(job.body());
  EXPECT_EQ(body["status"], "queued");
  EXPECT_EQ(body["spec"]["scenario"]["preset"], "D1");
  EXPECT_TRUE(body["preflight"]["runnable"].get<bool>());

  const auto list =
      json::parse(f.api.handle(Request{http::verb::get, "/api/v1/jobs?status=queued", 11}).body());
  EXPECT_EQ(list["total"], 1);
  EXPECT_FALSE(list["jobs"][0].contains("spec")) << "lists leave the spec out";
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs?status=done", 11}).result(),
            http::status::bad_request);
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs?limit=0", 11}).result(),
            http::status::bad_request);
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs?min_aspect_ratio=x", 11}).result(),
            http::status::bad_request);

  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs/" + id + "/series", 11}).result(),
            http::status::conflict);
  EXPECT_EQ(f.api.handle(post_json("/api/v1/jobs/" + id + "/cancel", "")).result(), http::status::accepted);
  EXPECT_EQ(json::parse(f.api.handle(Request{http::verb::get, "/api/v1/jobs/" + id, 11}).body())["status"],
            "cancelled");
  EXPECT_EQ(f.api.handle(post_json("/api/v1/jobs/" + id + "/cancel", "")).result(), http::status::conflict);
}

TEST(ServiceApi, InvalidAndUnknownIds) {
  Fixture f;
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs/..%2f..%2fetc", 11}).result(),
            http::status::bad_request);
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs/j000999-0000abcd", 11}).result(),
            http::status::not_found);
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs/j000999-0000abcd/result.h5", 11}).result(),
            http::status::not_found);
}

TEST(ServiceApi, QueueFullIs429) {
  Fixture f;
  f.config.max_queued = 2;
  for (int seed = 1; seed <= 2; ++seed)
    EXPECT_EQ(f.api
                  .handle(post_json("/api/v1/jobs",
                                    R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.seed": )" +
                                        std::to_string(seed) + "}}"))
                  .result(),
              http::status::created);
  EXPECT_EQ(f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D2", "resolution": "tiny"})")).result(),
            http::status::too_many_requests);
}

TEST(ServiceApi, FinishedResultsAreReusedUnlessForced) {
  Fixture f;
  const auto first = json::parse(
      f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D1", "resolution": "tiny"})")).body());
  const auto claimed = f.store.claim_next();
  f.store.finish(claimed->id, JobStatus::succeeded, json::object(), "", "");
  const auto again = f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D1", "resolution": "tiny",
                                                               "set": {"numerics.threads": 1}})"));
  EXPECT_EQ(again.result(), http::status::ok) << "threads do not change the physics: same hash";
  EXPECT_EQ(json::parse(again.body())["id"], first["id"]);
  EXPECT_TRUE(json::parse(again.body())["reused"].get<bool>());
  EXPECT_EQ(
      f.api.handle(post_json("/api/v1/jobs?force=1", R"({"preset": "D1", "resolution": "tiny"})")).result(),
      http::status::created);
}

TEST(ServiceApi, EveryScenarioOfTheSchemaIsAccepted) {
  // This build runs every scenario and option of the schema (dam break, air in
  // dry runs); specs it could not run would be answered 422 naming the field (check_supported).
  Fixture f;
  EXPECT_EQ(f.api
                .handle(post_json(
                    "/api/v1/jobs",
                    R"({"preset": "D1", "resolution": "tiny", "set": {"fluid.air_in_dry_runs": true}})"))
                .result(),
            http::status::created);
  EXPECT_EQ(
      f.api.handle(post_json("/api/v1/jobs", R"({"preset": "dam_break", "resolution": "tiny"})")).result(),
      http::status::created);
}

TEST(ServiceApi, TokenGuardsEverythingButHealthz) {
  ServerConfig config;
  config.token = "0123456789abcdef-secret";
  ServiceApi api(config);
  EXPECT_EQ(api.handle(Request{http::verb::get, "/healthz", 11}).result(), http::status::ok);
  Request schema{http::verb::get, "/api/v1/schema", 11};
  EXPECT_EQ(api.handle(schema).result(), http::status::unauthorized);
  schema.set(http::field::authorization, "Bearer wrong");
  EXPECT_EQ(api.handle(schema).result(), http::status::unauthorized);
  schema.set(http::field::authorization, "Basic 0123456789abcdef-secret");
  EXPECT_EQ(api.handle(schema).result(), http::status::unauthorized);
  schema.set(http::field::authorization, "Bearer 0123456789abcdef-secret");
  EXPECT_EQ(api.handle(schema).result(), http::status::ok);
}

TEST(ServiceApi, SecretsCompareByValue) {
  EXPECT_TRUE(secrets_equal("abc", "abc"));
  EXPECT_FALSE(secrets_equal("abc", "abd"));
  EXPECT_FALSE(secrets_equal("abc", "abcd"));
  EXPECT_FALSE(secrets_equal("", "a"));
}

}  // namespace
}  // namespace grainflow::server

namespace grainflow::server {
namespace {

// Every route the daemon serves is described in api/openapi.yaml, and every described path is served.
TEST(ServiceApi, RoutesMatchOpenApi) {
  std::ifstream in(std::string(GRAINFLOW_SOURCE_DIR) + "/api/openapi.yaml");
  ASSERT_TRUE(in);
  std::set<std::string> documented;
  std::string line, path;
  bool in_paths = false;
  while (std::getline(in, line)) {
    if (line == "paths:") {
      in_paths = true;
      continue;
    }
    if (!in_paths) continue;
    if (!line.empty() && line[0] != ' ') break;  // the next top-level key (components:)
    if (line.size() > 3 && line.rfind("  /", 0) == 0 && line.back() == ':') {
      path = line.substr(2, line.size() - 3);
    } else if (line.rfind("    ", 0) == 0 && line.size() > 5 && line[4] != ' ' && line.back() == ':') {
      std::string method = line.substr(4, line.size() - 5);
      for (auto& c : method) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      documented.insert(method + " " + path);
    }
  }
  Fixture f;
  const auto served = f.api.router().routes();
  EXPECT_EQ(std::set<std::string>(served.begin(), served.end()), documented);
}

}  // namespace
}  // namespace grainflow::server

namespace grainflow::server {
namespace {

TEST(ServiceApi, SweepKeepsTheColumnVolumeAndListsItsJobs) {
  Fixture f;
  const std::string body = R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": [0.5, 1.0, 1.46]})";
  const auto dry = f.api.handle(post_json("/api/v1/sweeps?dry_run=1", body));
  ASSERT_EQ(dry.result(), http::status::ok) << dry.body();
  const auto plan = json::parse(dry.body())["jobs"];
  ASSERT_EQ(plan.size(), 3u);
  const double area = 0.0975 * 0.049;
  for (const auto& j : plan) {
    EXPECT_NEAR(j["l0"].get<double>() * j["h0"].get<double>(), area, 1e-12);
    EXPECT_NEAR(j["h0"].get<double>() / j["l0"].get<double>(), j["aspect_ratio"].get<double>(), 1e-12);
  }
  EXPECT_EQ(f.store.count(JobStatus::queued), 0) << "a dry run queues nothing";

  const auto created = f.api.handle(post_json("/api/v1/sweeps", body));
  ASSERT_EQ(created.result(), http::status::created) << created.body();
  const auto id = json::parse(created.body())["id"].get<std::string>();
  EXPECT_EQ(f.store.count(JobStatus::queued), 3);
  const auto sweep = json::parse(f.api.handle(Request{http::verb::get, "/api/v1/sweeps/" + id, 11}).body());
  EXPECT_EQ(sweep["total"], 3);
  EXPECT_EQ(sweep["table"][2]["aspect_ratio"], 1.46);
  const auto list =
      json::parse(f.api.handle(Request{http::verb::get, "/api/v1/jobs?sweep=" + id, 11}).body());
  EXPECT_EQ(list["total"], 3);
}

TEST(ServiceApi, SweepAnalysisFitsTheFinishedRunsAndTakesAGivenBreak) {
  Fixture f;
  const std::string body =
      R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": [0.5, 1.0, 2.0, 4.0], "seeds": 2})";
  const auto created = f.api.handle(post_json("/api/v1/sweeps", body));
  ASSERT_EQ(created.result(), http::status::created) << created.body();
  const auto id = json::parse(created.body())["id"].get<std::string>();
  // The workers' part, by hand: each run finishes with the summary of a known law, (L-L0)/L0 = 1.5 a^0.8
  // times 1 +- 2 % between the two seeds, H/L0 = 0.9 a (H = 0.9 a l0), T_stop = 4 + a.
  int k = 0;
  while (auto job = f.store.claim_next()) {
    const double a = job->aspect_ratio, l0 = job->spec["column"]["l0"].get<double>();
    const double scatter = k++ % 2 ? 1.02 : 0.98;
    f.store.finish(job->id, JobStatus::succeeded,
                   {{"final_runout_deposit_over_l0", 1.5 * std::pow(a, 0.8) * scatter},
                    {"final_runout_over_l0", 1.0},
                    {"final_max_height", 0.9 * a * l0},
                    {"T_stop", 4.0 + a}},
                   "", "");
  }
  const auto sweep = json::parse(f.api.handle(Request{http::verb::get, "/api/v1/sweeps/" + id, 11}).body());
  const auto& analysis = sweep["analysis"];
  EXPECT_EQ(analysis["runs"], 8);
  EXPECT_EQ(analysis["runs_with_T_stop"], 8);
  const auto& runout = analysis["quantities"]["runout_over_l0"];
  ASSERT_EQ(runout["fit"]["segments"].size(), 1u) << runout.dump();  // one law: no break is chosen
  const auto& law = runout["fit"]["segments"][0];
  // The +-2 % scatter is the same at every ratio, so the least-squares law is the true one to rounding:
  // alpha = 0.8, lambda = 1.5 sqrt(0.98 1.02).
  EXPECT_NEAR(law["alpha"].get<double>(), 0.8, 1e-9);
  EXPECT_NEAR(law["lambda"].get<double>(), 1.5 * std::sqrt(0.98 * 1.02), 1e-9);
  EXPECT_LT(law["alpha_ci95"][0].get<double>(), 0.8);
  EXPECT_GT(law["alpha_ci95"][1].get<double>(), 0.8);
  ASSERT_EQ(runout["points"].size(), 4u);
  EXPECT_EQ(runout["points"][0]["runs"], 2);
  EXPECT_GT(runout["points"][0]["ci95"].get<double>(), 0.0);
  const auto& height = analysis["quantities"]["height_over_l0"]["fit"]["segments"][0];
  EXPECT_NEAR(height["alpha"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(height["lambda"].get<double>(), 0.9, 1e-9);
  EXPECT_NEAR(sweep["table"][0]["height_over_l0"].get<double>(), 0.9 * 0.5, 1e-12);
  // A given break splits the fit there, and each side gets the prefactor at the published exponent.
  const auto given = json::parse(
      f.api.handle(Request{http::verb::get, "/api/v1/sweeps/" + id + "?break_runout=1.5", 11}).body());
  const auto& fit = given["analysis"]["quantities"]["runout_over_l0"]["fit"];
  EXPECT_EQ(fit["break_rule"], "given");
  ASSERT_EQ(fit["segments"].size(), 2u);
  EXPECT_EQ(fit["segments"][0]["a_max"], 1.0);
  EXPECT_EQ(fit["segments"][1]["a_min"], 2.0);
  EXPECT_EQ(fit["segments"][0]["fixed_alpha"]["alpha"], 1.0);
  // A bad break is a 400 naming the field and the allowed range.
  for (const char* bad : {"break_height=0", "break_T_stop=abc", "break_runout=51"}) {
    const auto r = f.api.handle(Request{http::verb::get, "/api/v1/sweeps/" + id + "?" + bad, 11});
    EXPECT_EQ(r.result(), http::status::bad_request) << bad;
    const std::string field = std::string(bad).substr(0, std::string(bad).find('='));
    EXPECT_EQ(json::parse(r.body())["errors"][0]["field"], field) << r.body();
    EXPECT_NE(r.body().find("(0, 50]"), std::string::npos) << r.body();
  }
}

TEST(ServiceApi, SweepErrorsNameTheRatio) {
  Fixture f;
  // Keeping l0 = 0.0975 m, a = 2 makes h0 = 0.195 m: taller than the 0.15 m tank.
  const auto r =
      f.api.handle(post_json("/api/v1/sweeps", R"({"preset": "D1", "resolution": "tiny", "keep": "l0",
                                                             "aspect_ratios": [0.5, 2.0]})"));
  EXPECT_EQ(r.result(), http::status::bad_request);
  EXPECT_NE(r.body().find("aspect_ratios[1] (a = 2): column.h0"), std::string::npos) << r.body();
  EXPECT_EQ(f.api.handle(post_json("/api/v1/sweeps", R"({"preset": "D1", "aspect_ratios": []})")).result(),
            http::status::bad_request);
  EXPECT_EQ(f.api
                .handle(post_json("/api/v1/sweeps", R"({"preset": "D1", "aspect_ratios": {"from": 1, "to": 2,
                                                                                           "count": 500}})"))
                .result(),
            http::status::bad_request);
  EXPECT_EQ(
      f.api.handle(post_json("/api/v1/sweeps", R"({"preset": "dam_break", "aspect_ratios": [1]})")).result(),
      http::status::bad_request);
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/sweeps/s000001-00000000", 11}).result(),
            http::status::not_found);
}

}  // namespace
}  // namespace grainflow::server

namespace grainflow::server {
namespace {

TEST(ServiceApi, MetricsCountJobsAndRequests) {
  Fixture f;
  f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D1", "resolution": "tiny"})"));
  f.api.handle(Request{http::verb::get, "/api/v1/nothing", 11});
  const auto r = f.api.handle(Request{http::verb::get, "/metrics", 11});
  ASSERT_EQ(r.result(), http::status::ok);
  EXPECT_EQ(r[http::field::content_type], "text/plain; version=0.0.4");
  const std::string& text = r.body();
  EXPECT_NE(text.find("grainflow_jobs{status=\"queued\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("grainflow_http_requests_total{code=\"2xx\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("grainflow_http_requests_total{code=\"4xx\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("grainflow_http_request_duration_seconds_count 2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("grainflow_workers_busy 0\n"), std::string::npos) << text;
}

// A running job on MPI ranks: its ranks and their work imbalance (from its progress) are gauges.
TEST(ServiceApi, MetricsShowTheRanksAndImbalanceOfRunningJobsOnRanks) {
  Fixture f;
  f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D1", "resolution": "tiny"})"));
  f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D2", "resolution": "tiny"})"));
  const auto on_ranks = f.store.claim_next();
  const auto on_one_process = f.store.claim_next();
  ASSERT_TRUE(on_ranks && on_one_process);
  f.store.set_progress(on_ranks->id, {{"phase", "collapse"},
                                      {"particle_steps_per_s", 1e6},
                                      {"ranks", {{"ranks", 3}, {"rank_grid", {3, 1}}, {"imbalance", 1.25}}}});
  f.store.set_progress(on_one_process->id,
                       {{"phase", "collapse"}, {"particle_steps_per_s", 2e6}, {"ranks", nullptr}});
  const std::string text = f.api.handle(Request{http::verb::get, "/metrics", 11}).body();
  EXPECT_NE(text.find("grainflow_ranks_busy 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("grainflow_job_rank_imbalance{job=\"" + on_ranks->id + "\"} 1.25\n"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("grainflow_job_rank_imbalance{job=\"" + on_one_process->id), std::string::npos) << text;
  EXPECT_NE(text.find("grainflow_particle_steps_per_second 3e+06\n"), std::string::npos) << text;
}

// Every field of a sweep is type-checked: a wrong type is a 400 naming the field and the expected type.
TEST(ServiceApi, WronglyTypedSweepFieldsAre400NamingTheField) {
  Fixture f;
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {R"({"preset": 5, "aspect_ratios": [1]})", "preset", "a string"},
      {R"({"preset": {"x": 1}, "aspect_ratios": [1]})", "preset", "a string"},
      {R"({"preset": "D1", "resolution": 3, "aspect_ratios": [1]})", "resolution", "a string"},
      {R"({"preset": "D1", "keep": ["volume"], "aspect_ratios": [1]})", "keep", "a string"},
      {R"({"preset": "D1", "seeds": "2", "aspect_ratios": [1]})", "seeds", "an integer"},
      {R"({"preset": "D1", "seeds": 1.5, "aspect_ratios": [1]})", "seeds", "an integer"},
      {R"({"preset": "D1", "set": [1], "aspect_ratios": [1]})", "set", "an object"},
      {R"({"preset": "D1", "aspect_ratios": "1,2"})", "aspect_ratios", "a list"},
      {R"({"preset": "D1", "aspect_ratios": [1, "2"]})", "aspect_ratios", "is not a ratio"},
      {R"({"preset": "D1", "aspect_ratios": {"from": "1", "to": 2, "count": 3}})", "aspect_ratios.from",
       "a number"},
      {R"({"preset": "D1", "aspect_ratios": {"from": 1, "to": [2], "count": 3}})", "aspect_ratios.to",
       "a number"},
      {R"({"preset": "D1", "aspect_ratios": {"from": 1, "to": 2, "count": 2.5}})", "aspect_ratios.count",
       "an integer"},
      {R"({"preset": "D1", "aspect_ratios": {"from": 1, "to": 2, "count": 3, "step": 1}})",
       "aspect_ratios.step", "unknown field"},
  };
  for (const auto& [body, field, expected] : cases) {
    for (const char* target : {"/api/v1/sweeps", "/api/v1/sweeps?dry_run=1"}) {
      const auto r = f.api.handle(post_json(target, body));
      ASSERT_EQ(r.result(), http::status::bad_request) << body << ": " << r.body();
      const auto errors = json::parse(r.body())["errors"];
      bool named = false;
      for (const auto& e : errors)
        if (e["field"] == field && e["message"].get<std::string>().find(expected) != std::string::npos)
          named = true;
      EXPECT_TRUE(named) << body << ": " << r.body();
    }
  }
}

Request with_key(Request r, const std::string& key) {
  r.set("Idempotency-Key", key);
  return r;
}

TEST(ServiceApi, IdempotencyKeyReplaysTheFirstJobAndRefusesAnotherBody) {
  Fixture f;
  const std::string body = R"({"preset": "D1", "resolution": "tiny"})";
  const auto first = f.api.handle(with_key(post_json("/api/v1/jobs", body), "abc-123"));
  ASSERT_EQ(first.result(), http::status::created) << first.body();
  const std::string id = json::parse(first.body())["id"];
  // The same request again (other whitespace and key order: the same JSON): the same job.
  const auto again = f.api.handle(
      with_key(post_json("/api/v1/jobs", R"({ "resolution":"tiny", "preset":"D1" })"), "abc-123"));
  ASSERT_EQ(again.result(), http::status::ok) << again.body();
  EXPECT_EQ(json::parse(again.body())["id"], id);
  EXPECT_EQ(json::parse(again.body())["replayed"], true);
  EXPECT_EQ(again["Idempotent-Replayed"], "true");
  EXPECT_EQ(f.store.count(JobStatus::queued), 1);
  // The key with another request: 422 naming the header.
  const auto other = f.api.handle(
      with_key(post_json("/api/v1/jobs", R"({"preset": "D2", "resolution": "tiny"})"), "abc-123"));
  EXPECT_EQ(other.result(), http::status::unprocessable_entity) << other.body();
  EXPECT_NE(other.body().find("Idempotency-Key"), std::string::npos);
  const auto forced = f.api.handle(with_key(post_json("/api/v1/jobs?force=1", body), "abc-123"));
  EXPECT_EQ(forced.result(), http::status::unprocessable_entity) << "?force=1 is another request";
  const auto sweep = f.api.handle(with_key(post_json("/api/v1/sweeps", body), "abc-123"));
  EXPECT_EQ(sweep.result(), http::status::unprocessable_entity) << "a job's key is no sweep's";
  // Malformed keys: 400.
  for (const std::string& bad : {std::string(129, 'k'), std::string("tab\there"), std::string("\x7f")}) {
    const auto r = f.api.handle(with_key(post_json("/api/v1/jobs", body), bad));
    EXPECT_EQ(r.result(), http::status::bad_request) << r.body();
    EXPECT_NE(r.body().find("Idempotency-Key"), std::string::npos);
  }
  EXPECT_EQ(f.api.handle(with_key(post_json("/api/v1/jobs", body), std::string(128, 'k'))).result(),
            http::status::ok)
      << "a 128-character key is fine (and the spec attaches to its queued twin)";
  EXPECT_EQ(f.store.count(JobStatus::queued), 1);
}

TEST(ServiceApi, IdempotencyKeyReplaysTheFirstSweep) {
  Fixture f;
  const std::string body = R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": [0.5, 1]})";
  const auto first = f.api.handle(with_key(post_json("/api/v1/sweeps", body), "sweep-1"));
  ASSERT_EQ(first.result(), http::status::created) << first.body();
  const auto again = f.api.handle(with_key(post_json("/api/v1/sweeps", body), "sweep-1"));
  ASSERT_EQ(again.result(), http::status::ok) << again.body();
  EXPECT_EQ(json::parse(again.body())["id"], json::parse(first.body())["id"]);
  EXPECT_EQ(json::parse(again.body())["jobs"], json::parse(first.body())["jobs"]);
  EXPECT_EQ(json::parse(again.body())["replayed"], true);
  EXPECT_EQ(f.store.count(JobStatus::queued), 2);
  const auto other = f.api.handle(
      with_key(post_json("/api/v1/sweeps", R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": [2]})"),
               "sweep-1"));
  EXPECT_EQ(other.result(), http::status::unprocessable_entity) << other.body();
}

TEST(ServiceApi, ATwinOfAQueuedOrRunningJobAttachesUnlessForced) {
  Fixture f;
  const std::string body = R"({"preset": "D1", "resolution": "tiny"})";
  const auto first = f.api.handle(post_json("/api/v1/jobs", body));
  ASSERT_EQ(first.result(), http::status::created);
  const std::string id = json::parse(first.body())["id"];
  const auto queued_twin = f.api.handle(post_json("/api/v1/jobs", body));
  EXPECT_EQ(queued_twin.result(), http::status::ok) << queued_twin.body();
  EXPECT_EQ(json::parse(queued_twin.body())["id"], id);
  EXPECT_EQ(json::parse(queued_twin.body())["attached"], true);
  f.store.claim_next();
  const auto running_twin = f.api.handle(post_json("/api/v1/jobs", body));
  EXPECT_EQ(json::parse(running_twin.body())["id"], id);
  EXPECT_EQ(json::parse(running_twin.body())["status"], "running");
  const auto forced = f.api.handle(post_json("/api/v1/jobs?force=1", body));
  EXPECT_EQ(forced.result(), http::status::created);
  EXPECT_NE(json::parse(forced.body())["id"], id);
}

TEST(ServiceApi, LowFreeSpaceRefusesNewWorkWith507ButNotReads) {
  Fixture f;
  f.config.min_free_mb = std::int64_t{1} << 30;  // 1 PiB: more than any test machine has free
  const std::string body = R"({"preset": "D1", "resolution": "tiny"})";
  const auto job = f.api.handle(post_json("/api/v1/jobs", body));
  EXPECT_EQ(job.result(), http::status::insufficient_storage) << job.body();
  EXPECT_NE(job.body().find("--min-free-mb"), std::string::npos) << job.body();
  EXPECT_NE(job.body().find("bytes free"), std::string::npos) << job.body();
  EXPECT_EQ(f.api.handle(post_json("/api/v1/sweeps", R"({"preset": "D1", "aspect_ratios": [1]})")).result(),
            http::status::insufficient_storage);
  EXPECT_EQ(f.api.handle(post_json("/api/v1/jobs?dry_run=1", body)).result(), http::status::ok);
  EXPECT_EQ(f.api.handle(Request{http::verb::get, "/api/v1/jobs", 11}).result(), http::status::ok);
  f.config.min_free_mb = 0;
  EXPECT_EQ(f.api.handle(post_json("/api/v1/jobs", body)).result(), http::status::created) << "0 = no check";
}

TEST(DiskSpace, ThresholdAndNoSpaceErrors) {
  EXPECT_EQ(low_space_message(100, 0), "") << "0 disables the check";
  EXPECT_EQ(low_space_message(std::uint64_t{256} << 20, 256), "");
  const auto message = low_space_message((std::uint64_t{256} << 20) - 1, 256);
  EXPECT_NE(message.find(std::to_string((std::uint64_t{256} << 20) - 1) + " bytes free"), std::string::npos)
      << message;
  EXPECT_NE(message.find("--min-free-mb 256"), std::string::npos) << message;
  EXPECT_EQ(min_free_bytes(std::int64_t{1} << 62), std::numeric_limits<std::uint64_t>::max())
      << "no overflow";
  EXPECT_TRUE(is_no_space_error("SQLite: database or disk is full"));
  EXPECT_TRUE(is_no_space_error("cannot write x.gfck: No space left on device"));
  EXPECT_FALSE(is_no_space_error("stored spec no longer parses"));
  EXPECT_TRUE(free_bytes(std::filesystem::temp_directory_path()).has_value());
  EXPECT_FALSE(free_bytes("/no/such/directory/anywhere").has_value());
}

TEST(ServiceApi, CancellingAQueuedJobRemovesItsCheckpoints) {
  Fixture f;
  const auto created = f.api.handle(post_json("/api/v1/jobs", R"({"preset": "D1", "resolution": "tiny"})"));
  const std::string id = json::parse(created.body())["id"];
  // As left by a run the daemon's shutdown interrupted: queued, with checkpoints to resume from.
  std::filesystem::create_directories(f.layout.checkpoint_dir(id));
  std::ofstream(f.layout.checkpoint_dir(id) / "ckpt-00000001.gfck") << "x";
  const auto r = f.api.handle(post_json("/api/v1/jobs/" + id + "/cancel", ""));
  EXPECT_EQ(r.result(), http::status::accepted) << r.body();
  EXPECT_EQ(json::parse(r.body())["status"], "cancelled");
  EXPECT_FALSE(std::filesystem::exists(f.layout.checkpoint_dir(id)));
}

}  // namespace
}  // namespace grainflow::server
