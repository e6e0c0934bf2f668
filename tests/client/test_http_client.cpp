// The daemon client's pure parts: server URLs, the Server-Sent Events parser, exit codes, error lines,
// progress text, CSV of the series, --set typing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_commands.hpp"
#include "http_client.hpp"
#include "spec_commands.hpp"

namespace {

using namespace grainflow::cli;
using nlohmann::json;

TEST(ServerUrl, AcceptsHostAndPortOnly) {
  std::string reason;
  auto url = parse_server_url("http://127.0.0.1:8080", reason);
  ASSERT_TRUE(url) << reason;
  EXPECT_EQ(url->host, "127.0.0.1");
  EXPECT_EQ(url->port, "8080");
  url = parse_server_url("http://example.org/", reason);
  ASSERT_TRUE(url) << reason;
  EXPECT_EQ(url->port, "80");
  url = parse_server_url("http://[::1]:9000", reason);
  ASSERT_TRUE(url) << reason;
  EXPECT_EQ(url->host, "::1");
  EXPECT_EQ(url->port, "9000");
}

TEST(ServerUrl, RejectsWithAReason) {
  std::string reason;
  EXPECT_FALSE(parse_server_url("https://host:443", reason));
  EXPECT_NE(reason.find("https is not supported"), std::string::npos) << reason;
  EXPECT_FALSE(parse_server_url("127.0.0.1:8080", reason));
  EXPECT_NE(reason.find("not of the form http://host:port"), std::string::npos) << reason;
  EXPECT_FALSE(parse_server_url("http://host:99999", reason));
  EXPECT_NE(reason.find("[1, 65535]"), std::string::npos) << reason;
  EXPECT_FALSE(parse_server_url("http://host:80/api", reason));
  EXPECT_FALSE(parse_server_url("http://:80", reason));
  EXPECT_FALSE(parse_server_url("http://host:", reason));
}

TEST(SseParser, SplitsEventsAcrossArbitraryChunks) {
  const std::string stream =
      "id: 1\nevent: job\ndata: {\"a\":1}\n\n: keepalive\n\nid: 2\r\nevent: job\r\ndata: {\"a\":\r\ndata: "
      "2}\r\n\r\n"
      "data: no event name\n\n";
  // Every split point gives the same events.
  for (std::size_t split = 0; split <= stream.size(); ++split) {
    SseParser parser;
    std::vector<SseEvent> events;
    const auto collect = [&](const SseEvent& e) { events.push_back(e); };
    parser.feed(std::string_view(stream).substr(0, split), collect);
    parser.feed(std::string_view(stream).substr(split), collect);
    ASSERT_EQ(events.size(), 3u) << "split at " << split;
    EXPECT_EQ(events[0].id, "1");
    EXPECT_EQ(events[0].event, "job");
    EXPECT_EQ(events[0].data, "{\"a\":1}");
    EXPECT_EQ(events[1].id, "2");
    EXPECT_EQ(events[1].data, "{\"a\":\n2}");
    EXPECT_EQ(events[2].event, "message");
    EXPECT_EQ(events[2].id, "2") << "the last event id persists";
    EXPECT_EQ(parser.comments(), 1u);
  }
}

TEST(ExitCodes, FollowHttpStatusAndJobOutcome) {
  EXPECT_EQ(exit_code_for_http(400, true), exit_invalid_spec);
  EXPECT_EQ(exit_code_for_http(400, false), exit_usage);
  EXPECT_EQ(exit_code_for_http(401, false), exit_unauthorized);
  EXPECT_EQ(exit_code_for_http(404, false), exit_not_found);
  EXPECT_EQ(exit_code_for_http(409, false), exit_failure);
  EXPECT_EQ(exit_code_for_http(422, false), exit_invalid_spec);
  EXPECT_EQ(exit_code_for_http(429, false), exit_failure);
  EXPECT_EQ(exit_code_for_http(500, false), exit_unreachable);
  EXPECT_EQ(exit_code_for_http(503, false), exit_unreachable);
  EXPECT_EQ(exit_code_for_job("succeeded"), 0);
  EXPECT_EQ(exit_code_for_job("cancelled"), 4);
  EXPECT_EQ(exit_code_for_job("failed"), 5);
  EXPECT_EQ(exit_code_for_job("running"), -1);
  EXPECT_TRUE(is_terminal("failed"));
  EXPECT_FALSE(is_terminal("queued"));
}

TEST(ErrorLines, FieldErrorsAsTheServerWroteThem) {
  const json body = {
      {"error", "the job spec is invalid"},
      {"errors",
       {{{"field", "column.phi0"}, {"message", "column.phi0: 0.9 is outside the allowed range"}},
        {{"field", "grains.diamter"}, {"message", "grains.diamter: unknown field"}}}},
      {"warnings", {{{"field", "x"}, {"message", "x: risky"}}}}};
  const auto lines = error_lines(400, body.dump());
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "error: column.phi0: 0.9 is outside the allowed range");
  EXPECT_EQ(lines[1], "error: grains.diamter: unknown field");
  EXPECT_EQ(lines[2], "warning: x: risky");
  EXPECT_EQ(error_lines(404, R"({"error": "no job j000009-00000000"})"),
            std::vector<std::string>{"error: no job j000009-00000000"});
  EXPECT_EQ(error_lines(502, "<html>Bad gateway</html>\n"),
            std::vector<std::string>{"error: grainflowd answered HTTP 502: <html>Bad gateway</html>"});
}

TEST(Progress, TextAndBar) {
  const json job = {{"status", "running"},
                    {"progress",
                     {{"phase", "collapse"},
                      {"fraction", 0.453},
                      {"T", 1.234},
                      {"eta_s", 12.4},
                      {"particle_steps_per_s", 3.4e6}}}};
  EXPECT_EQ(progress_text(job), "collapse  45.3%  T 1.23  ETA 12 s  3.40e+06 particle-steps/s");
  EXPECT_EQ(progress_text({{"status", "queued"}, {"progress", nullptr}}), "waiting for a worker");
  json on_ranks = job;  // a run on ranks: its boxes and the grains' imbalance at the end
  on_ranks["progress"]["ranks"] = {
      {"ranks", 4}, {"rank_grid", {2, 2}}, {"migrations", 7}, {"imbalance", 1.034}, {"worst_imbalance", 1.2}};
  EXPECT_EQ(progress_text(on_ranks),
            "collapse  45.3%  T 1.23  ETA 12 s  3.40e+06 particle-steps/s  4 ranks (2 x 2), imbalance 1.03");
  EXPECT_EQ(ranks_text({{"ranks", 2}, {"rank_grid", {2, 1}}}), "2 ranks (2 x 1)");  // a dam break's boxes
  // The packing: the settling energy against its threshold, and in the restore the grains still above the
  // speed threshold against how many may be left (null in the fill: left out).
  json packing = {{"status", "running"},
                  {"progress",
                   {{"phase", "packing"},
                    {"fraction", 0.8},
                    {"eta_s", 600.0},
                    {"particle_steps_per_s", 1.01e7},
                    {"packing",
                     {{"stage", "fill"},
                      {"grains", 1087081},
                      {"kinetic_ratio", 2.4e-5},
                      {"kinetic_tolerance", 1e-5},
                      {"fast_grains", nullptr},
                      {"fast_grains_allowed", nullptr}}}}}};
  EXPECT_EQ(
      progress_text(packing),
      "packing  80.0%  fill, 1087081 grains, KE 2.4e-05 / 1.0e-05  ETA 600 s  1.01e+07 particle-steps/s");
  packing["progress"]["packing"]["stage"] = "restore";
  packing["progress"]["packing"]["fast_grains"] = 37;
  packing["progress"]["packing"]["fast_grains_allowed"] = 10;
  EXPECT_EQ(progress_text(packing),
            "packing  80.0%  restore, 1087081 grains, KE 2.4e-05 / 1.0e-05, fast grains 37 / 10  ETA 600 s  "
            "1.01e+07 particle-steps/s");
  EXPECT_EQ(progress_bar(0.5, 10), "[#####.....]");
  EXPECT_EQ(progress_bar(2.0, 4), "[####]");
  EXPECT_EQ(progress_bar(std::nan(""), 4), "[....]");
}

TEST(Series, CsvHasTimeFirstUnitsAndEveryRow) {
  const json reply = {
      {"series", {{"runout", {0.0, 0.5, 1.25}}, {"T", {0.0, 1.0, 2.0}}, {"t", {0.0, 0.1, 0.2}}}},
      {"units", {{"runout", "m"}, {"T", "1"}, {"t", "s"}}}};
  EXPECT_EQ(series_csv(reply), "t [s],T,runout [m]\n0,0,0\n0.1,1,0.5\n0.2,2,1.25\n");
}

TEST(SetObject, TypesValuesByTheParameterTable) {
  std::vector<std::string> bad;
  const json set = set_object({"numerics.end_T=1.5", "numerics.seed=3", "grains.diamter=2", "oops"}, bad);
  EXPECT_EQ(set["numerics.end_T"], 1.5);
  EXPECT_EQ(set["numerics.seed"], 3);
  EXPECT_EQ(set["grains.diamter"], "2") << "unknown paths go as text; the daemon names the field";
  EXPECT_EQ(bad, std::vector<std::string>{"oops"});
}

}  // namespace
