// The API as a pure function: routes, validation errors, authentication.
#include <cctype>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "grainflow/api/schema.hpp"
#include "service_api.hpp"

namespace grainflow::server {
namespace {

using nlohmann::json;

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
  EXPECT_EQ(presets["presets"].size(), 6u);
}

TEST(ServiceApi, DryRunValidatesAndEstimates) {
  ServerConfig config;
  ServiceApi api(config);
  const auto r = api.handle(post_json("/api/v1/jobs?dry_run=1", R"({"preset": "D2", "resolution": "tiny"})"));
  ASSERT_EQ(r.result(), http::status::ok) << r.body();
  const auto body = json::parse(r.body());
  EXPECT_EQ(body["spec"]["column"]["h0"], 0.084);
  EXPECT_EQ(body["spec_hash"].get<std::string>().size(), 64u);
  EXPECT_LE(body["estimate"]["grains"].get<int>(), 2000);
}

TEST(ServiceApi, InvalidSpecIs400WithEveryFieldError) {
  ServerConfig config;
  ServiceApi api(config);
  const auto r = api.handle(post_json(
      "/api/v1/jobs?dry_run=1", R"({"preset": "S1", "set": {"fluid.depth": 0.01, "grains.diamter": 1}})"));
  EXPECT_EQ(r.result(), http::status::bad_request);
  const auto body = json::parse(r.body());
  ASSERT_EQ(body["errors"].size(), 2u) << r.body();
  EXPECT_EQ(body["errors"][0]["field"], "grains.diamter");
  EXPECT_EQ(body["errors"][1]["field"], "fluid.depth");
}

TEST(ServiceApi, ServiceLimitsApply) {
  ServerConfig config;
  config.limits.max_grains = 1000;
  ServiceApi api(config);
  const auto r = api.handle(post_json("/api/v1/jobs?dry_run=1", R"({"preset": "D1", "resolution": "tiny"})"));
  EXPECT_EQ(r.result(), http::status::bad_request);
  EXPECT_NE(r.body().find("more than the limit of 1000"), std::string::npos) << r.body();
}

TEST(ServiceApi, MalformedJsonAndWrongContentType) {
  ServerConfig config;
  ServiceApi api(config);
  const auto broken = api.handle(post_json("/api/v1/jobs?dry_run=1", R"({"preset": )"));
  EXPECT_EQ(broken.result(), http::status::bad_request);
  EXPECT_NE(broken.body().find("not valid JSON"), std::string::npos);
  Request text{http::verb::post, "/api/v1/jobs?dry_run=1", 11};
  text.set(http::field::content_type, "text/plain");
  text.body() = "{}";
  EXPECT_EQ(api.handle(text).result(), http::status::unsupported_media_type);
}

TEST(ServiceApi, RunningJobsIsNotAvailableYetAndSaysSo) {
  ServerConfig config;
  ServiceApi api(config);
  const auto r = api.handle(post_json("/api/v1/jobs", R"({"preset": "D1"})"));
  EXPECT_EQ(r.result(), http::status::not_implemented);
  EXPECT_NE(r.body().find("dry_run=1"), std::string::npos);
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
    if (line.size() > 3 && line.rfind("  /", 0) == 0 && line.back() == ':') {
      path = line.substr(2, line.size() - 3);
    } else if (line.rfind("    ", 0) == 0 && line.size() > 5 && line[4] != ' ' && line.back() == ':') {
      std::string method = line.substr(4, line.size() - 5);
      for (auto& c : method) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      documented.insert(method + " " + path);
    }
  }
  ServerConfig config;
  ServiceApi api(config);
  const auto served = api.router().routes();
  EXPECT_EQ(std::set<std::string>(served.begin(), served.end()), documented);
}

}  // namespace
}  // namespace grainflow::server
