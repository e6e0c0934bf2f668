#include <gtest/gtest.h>

#include "http/router.hpp"

namespace grainflow::server {
namespace {

Request make(http::verb method, const std::string& target) {
  Request r{method, target, 11};
  return r;
}

TEST(Router, MatchesPatternsAndExtractsParameters) {
  Router router;
  router.add(http::verb::get, "/api/v1/jobs/{id}", [](const Request& req, const PathParams& p) {
    return json_response(req, http::status::ok, {{"id", p.at("id")}});
  });
  const auto r = router.handle(make(http::verb::get, "/api/v1/jobs/abc123?x=1"));
  EXPECT_EQ(r.result(), http::status::ok);
  EXPECT_EQ(nlohmann::json::parse(r.body())["id"], "abc123");
  EXPECT_EQ(router.handle(make(http::verb::get, "/api/v1/jobs")).result(), http::status::not_found);
  EXPECT_EQ(router.handle(make(http::verb::get, "/api/v1/jobs/a/b")).result(), http::status::not_found);
}

TEST(Router, WrongMethodIs405WithAllow) {
  Router router;
  router.add(http::verb::post, "/x", [](const Request& req, const PathParams&) {
    return json_response(req, http::status::created, {});
  });
  const auto r = router.handle(make(http::verb::delete_, "/x"));
  EXPECT_EQ(r.result(), http::status::method_not_allowed);
  EXPECT_EQ(r[http::field::allow], "POST");
}

TEST(Router, HeadIsServedByGetWithoutBody) {
  Router router;
  router.add(http::verb::get, "/x", [](const Request& req, const PathParams&) {
    return json_response(req, http::status::ok, {{"a", 1}});
  });
  const auto r = router.handle(make(http::verb::head, "/x"));
  EXPECT_EQ(r.result(), http::status::ok);
  EXPECT_TRUE(r.body().empty());
}

TEST(Message, QueryParameters) {
  const Request r = make(http::verb::get, "/p?dry_run=1&force&x=a%20b");
  EXPECT_EQ(request_path(r), "/p");
  EXPECT_EQ(query_parameter(r, "dry_run"), "1");
  EXPECT_EQ(query_parameter(r, "force"), "1");
  EXPECT_EQ(query_parameter(r, "missing"), "");
}

}  // namespace
}  // namespace grainflow::server
