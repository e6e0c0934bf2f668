// grainflowd running a job on two MPI ranks (numerics.ranks = 2): the local executor starts it through
// mpirun, follows its progress, runs a dam break's fluid on the ranks, cancels a job, and refuses more ranks
// than --max-ranks or a job that cannot run on ranks with a field error. Release build only (label mpi):
// LeakSanitizer reports Open MPI's own allocations in any MPI program, and the sanitizer builds do not build
// the `grainflow` CLI the ranks run.
#include "daemon_process.hpp"

namespace {

using namespace grainflow_test;
using nlohmann::json;
namespace http = boost::beast::http;

std::vector<std::string> daemon_args(int max_ranks) {
  return {"--workers",          "1",           "--threads-per-job",      "2", "--packing-cache",
          GRAINFLOW_TEST_CACHE, "--max-ranks", std::to_string(max_ranks)};
}

std::string submit(unsigned short port, const std::string& body) {
  const Reply r = request_once(port, http::verb::post, "/api/v1/jobs", body);
  EXPECT_EQ(r.status, 201u) << r.body;
  return json::parse(r.body).value("id", "");
}

TEST(DaemonRanks, AJobOnTwoRanksRunsThroughMpirunWithItsProgress) {
  Daemon d(daemon_args(2));
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string id = submit(
      d.port(),
      R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 3.0, "numerics.ranks": 2}})");
  // Progress of the collapse phase, read from the ranks' run while it runs, with the ranks' layout and
  // their work imbalance (max / mean, at least 1 by definition; at most the 1.15 goal below).
  const json running = wait_for(d.port(), id, [](const json& j) {
    return finished(j) || (j["progress"].is_object() && j["progress"].value("phase", "") == "collapse" &&
                           j["progress"]["ranks"].is_object());
  });
  ASSERT_EQ(running["progress"].value("phase", ""), "collapse") << running.dump();
  const json& ranks = running["progress"]["ranks"];
  EXPECT_EQ(ranks["ranks"], 2) << ranks.dump();
  EXPECT_EQ(ranks["rank_grid"], json::array({2, 1})) << ranks.dump();
  EXPECT_GE(ranks["imbalance"].get<double>(), 1.0) << ranks.dump();
  EXPECT_LE(ranks["imbalance"].get<double>(), 1.15) << ranks.dump();
  // /metrics while it runs: the ranks in use and the job's imbalance. Checked when the job was still running
  // after the scrape (it runs for seconds past its first collapse report; a scrape that raced its end would
  // rightly show neither).
  const std::string metrics = request_once(d.port(), http::verb::get, "/metrics").body;
  const json after = json::parse(request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id).body);
  if (after["status"] == "running") {
    EXPECT_NE(metrics.find("grainflow_ranks_busy 2\n"), std::string::npos) << metrics;
    EXPECT_NE(metrics.find("grainflow_job_rank_imbalance{job=\"" + id + "\"} "), std::string::npos)
        << metrics;
  } else {
    std::cerr << "the job ended before /metrics was read; its rank lines were not checked\n";
  }
  const json job = wait_for(d.port(), id, finished);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << d.output();
  EXPECT_EQ(job["summary"]["ranks"], 2);
  EXPECT_EQ(job["summary"]["rank_grid"], json::array({2, 1}));
  EXPECT_GT(job["summary"]["migrations"].get<int>(), 1);  // grains changed ranks after the first distribution
  // The load-balance goal of docs/parallel.md (max / mean work of the ranks at most 1.15), here on 2 ranks
  // through T = 3.
  EXPECT_LE(job["summary"]["worst_imbalance"].get<double>(), 1.15);
  EXPECT_GT(job["summary"]["grains"].get<int>(), 1000);
  const Reply series = request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/series");
  ASSERT_EQ(series.status, 200u) << series.body;
  EXPECT_EQ(json::parse(series.body)["series"]["T"].size(), 31U);  // T = 0, 0.1, ..., 3
}

// The dam break's fluid on two ranks through the same executor: the job succeeds with the boxes' layout in
// its summary and its series (their agreement with one process: RunOnRanks.TheDamBreak…; numerics.ranks is
// not part of the spec hash, so the same spec on one process would attach to this job).
TEST(DaemonRanks, ADamBreakOnTwoRanksRunsItsFluidOnTheBoxes) {
  Daemon d(daemon_args(2));
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string id =
      submit(d.port(), R"({"preset": "dam_break", "resolution": "tiny", "set": {"numerics.ranks": 2}})");
  const json job = wait_for(d.port(), id, finished);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << d.output();
  EXPECT_EQ(job["summary"]["ranks"], 2);
  EXPECT_EQ(job["summary"]["rank_grid"], json::array({2, 1}));
  const Reply r = request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/series");
  ASSERT_EQ(r.status, 200u) << r.body;
  const auto front = json::parse(r.body)["series"]["water_front_over_a"].get<std::vector<double>>();
  ASSERT_GT(front.size(), 10U);
  // The surge: from the column's width (Z = 1, to within a cell: 0.6 m / 53 cells = 0.2 a) to beyond 5 a
  // within the preset's T (Martin & Moyce).
  EXPECT_NEAR(front.front(), 1.0, 0.2);
  EXPECT_GT(front.back(), 5.0);
}

// The submerged collapse: its grains and its water on the same boxes of two ranks (the coupling on ranks).
TEST(DaemonRanks, ASubmergedCollapseOnTwoRanksRunsItsCouplingOnTheBoxes) {
  Daemon d(daemon_args(2));
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string id = submit(
      d.port(),
      R"({"preset": "S1", "resolution": "tiny", "set": {"numerics.end_T": 1.0, "numerics.ranks": 2}})");
  const json job = wait_for(d.port(), id, finished);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << d.output();
  EXPECT_EQ(job["summary"]["ranks"], 2);
  const Reply r = request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/series");
  ASSERT_EQ(r.status, 200u) << r.body;
  const auto surface = json::parse(r.body)["series"]["water_surface_max"].get<std::vector<double>>();
  ASSERT_GE(surface.size(), 10U);
  // Still water 0.07 m deep at the start (S1, paper Table 1; the column sum of alpha_1 h_z gives the level
  // set at t = 0), raised by the water the collapsing column displaces: 0.3 mm by T = 1 and 1.3 mm by T = 4
  // in the one-process and the 2-rank runs alike. Bounds: 1e-6 m at the start, 3 mm at the end.
  EXPECT_NEAR(surface.front(), 0.07, 1e-6);
  EXPECT_GT(surface.back(), surface.front());
  EXPECT_LT(surface.back(), 0.07 + 0.003);
}

TEST(DaemonRanks, CancelStopsAJobOnRanksAndKeepsItsPartialResult) {
  Daemon d(daemon_args(2));
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string id = submit(
      d.port(),
      R"({"preset": "D2", "resolution": "tiny", "set": {"numerics.end_T": 4.0, "numerics.ranks": 2}})");
  wait_for(d.port(), id, [](const json& j) {
    return finished(j) || (j["progress"].is_object() && j["progress"].value("phase", "") == "collapse");
  });
  const auto asked = std::chrono::steady_clock::now();
  EXPECT_EQ(request_once(d.port(), http::verb::post, "/api/v1/jobs/" + id + "/cancel").status, 202u);
  const json job = wait_for(d.port(), id, finished, 60);
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count();
  EXPECT_EQ(job["status"], "cancelled") << job.dump() << d.output();
  // SIGTERM through mpirun to both ranks, rank 0's stop checkpoint and result file: a few seconds at most.
  EXPECT_LT(latency, 10.0);
  EXPECT_LT(job["summary"].value("final_T", 4.0), 4.0);
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/series").status, 200u);
}

TEST(DaemonRanks, RanksAboveTheLimitOrForAScenarioThatCannotUseThemAreFieldErrors) {
  Daemon one(daemon_args(1));
  ASSERT_NE(one.port(), 0) << one.output();
  const Reply above = request_once(one.port(), http::verb::post, "/api/v1/jobs",
                                   R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.ranks": 2}})");
  EXPECT_EQ(above.status, 400u) << above.body;
  EXPECT_NE(above.body.find("numerics.ranks"), std::string::npos) << above.body;
  EXPECT_NE(above.body.find("limit of 1 rank per job"), std::string::npos) << above.body;

  Daemon two(daemon_args(2));
  ASSERT_NE(two.port(), 0) << two.output();
  const Reply settling =
      request_once(two.port(), http::verb::post, "/api/v1/jobs",
                   R"({"preset": "settling", "resolution": "tiny", "set": {"numerics.ranks": 2}})");
  EXPECT_EQ(settling.status, 400u) << settling.body;
  EXPECT_NE(settling.body.find("only the collapse and the dam break run on several ranks"), std::string::npos)
      << settling.body;
}

}  // namespace
