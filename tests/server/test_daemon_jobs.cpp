// grainflowd running real tiny jobs: results identical to a local run, cancel, dedupe, kill -9 recovery.
#include "daemon_process.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace {

using namespace grainflow_test;
using nlohmann::json;
namespace http = boost::beast::http;

const std::string cache = GRAINFLOW_TEST_CACHE;  // packings shared with the other tiny-run tests

std::vector<std::string> daemon_args() {
  return {"--workers", "1", "--threads-per-job", "2", "--packing-cache", cache};
}

std::string submit(unsigned short port, const std::string& body, unsigned expected = 201) {
  const Reply r = request_once(port, http::verb::post, "/api/v1/jobs", body);
  EXPECT_EQ(r.status, expected) << r.body;
  return json::parse(r.body).value("id", "");
}

// The same spec run locally by the library, as `grainflow run` does, with the daemon's thread count.
std::map<std::string, std::vector<double>> local_series(const json& spec_json, const std::string& name) {
  grainflow::api::JobSpec spec;
  EXPECT_TRUE(grainflow::api::apply_json(spec_json, spec).ok());
  const auto out =
      std::filesystem::temp_directory_path() / ("grainflow-local-" + std::to_string(::getpid()) + name);
  grainflow::run::RunOptions options;
  options.output = out;
  options.threads = 2;
  options.packing_cache_dir = cache;
  grainflow::run::run_job(spec, options);
  grainflow::io::ResultReader reader(out);
  std::map<std::string, std::vector<double>> series;
  for (const auto& n : reader.series_names()) series[n] = reader.series(n);
  std::filesystem::remove(out);
  return series;
}

std::map<std::string, std::vector<double>> daemon_series(unsigned short port, const std::string& id) {
  const Reply r = request_once(port, http::verb::get, "/api/v1/jobs/" + id + "/series");
  EXPECT_EQ(r.status, 200u) << r.body;
  std::map<std::string, std::vector<double>> series;
  const json body = json::parse(r.body);
  for (const auto& [name, values] : body["series"].items()) series[name] = values.get<std::vector<double>>();
  return series;
}

TEST(DaemonJobs, TinyRunMatchesALocalRunAndIsReused) {
  Daemon d(daemon_args());
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string body = R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 1.0}})";
  const std::string id = submit(d.port(), body);
  const json job = wait_for(d.port(), id, finished);
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_GT(job["summary"]["grains"].get<int>(), 1000);
  // JSON numbers round-trip doubles exactly, so the comparison is bitwise.
  EXPECT_EQ(daemon_series(d.port(), id), local_series(job["spec"], "a.h5"));

  const Reply file = request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/result.h5");
  EXPECT_EQ(file.status, 200u);
  EXPECT_EQ(file.body.substr(1, 3), "HDF");

  // Same physics again: the finished job is returned, not run twice.
  const Reply again = request_once(d.port(), http::verb::post, "/api/v1/jobs", body);
  EXPECT_EQ(again.status, 200u);
  EXPECT_EQ(json::parse(again.body)["id"], id);
  const json list =
      json::parse(request_once(d.port(), http::verb::get, "/api/v1/jobs?status=succeeded").body);
  EXPECT_EQ(list["total"], 1);
}

TEST(DaemonJobs, CancelStopsARunningJobAndKeepsItsPartialResult) {
  Daemon d(daemon_args());
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string id =
      submit(d.port(), R"({"preset": "D2", "resolution": "tiny", "set": {"numerics.end_T": 4.0}})");
  wait_for(d.port(), id, [](const json& j) {
    return j["status"] == "running" && j["progress"].is_object() && j["progress"]["phase"] == "collapse";
  });
  const auto asked = std::chrono::steady_clock::now();
  EXPECT_EQ(request_once(d.port(), http::verb::post, "/api/v1/jobs/" + id + "/cancel").status, 202u);
  const json job = wait_for(d.port(), id, finished, 30);
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count();
  EXPECT_EQ(job["status"], "cancelled");
  EXPECT_LT(latency, 3.0) << "stops within a second, plus the 0.2 s polling of this test and the file write";
  EXPECT_LT(job["summary"]["final_T"].get<double>(), 4.0);
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/series").status, 200u);
}

TEST(DaemonJobs, KillMinus9WhileRunningThenRestartResumesFromTheCheckpoint) {
  const auto data_dir =
      std::filesystem::temp_directory_path() / ("grainflowd-restart-" + std::to_string(::getpid()));
  std::filesystem::remove_all(data_dir);
  // Checkpoints every 0.3 s of wall time instead of 60 s, so that one exists well before the kill.
  ::setenv("GRAINFLOW_CHECKPOINT_INTERVAL_S", "0.3", 1);
  std::string id;
  double checkpoint_T = -1.0;
  {
    Daemon d(daemon_args(), data_dir);
    ASSERT_NE(d.port(), 0) << d.output();
    // Same packing as the first test (cached), another end time: a new job that is killed mid-collapse. Its
    // collapse lasts about 5 s on 2 threads, many times the 0.2 s polls below and the 0.3 s checkpoint
    // interval (to T = 1.2, 1.5 s, a loaded machine could let it finish between two polls).
    id = submit(d.port(), R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 4.0}})");
    wait_for(d.port(), id, [](const json& j) {
      return j["status"] == "running" && j["progress"].is_object() && j["progress"]["phase"] == "collapse";
    });
    // Wait for a checkpoint of the collapse (jobs/<id>/checkpoints/ckpt-*.gfck), then kill -9.
    const auto checkpoints = data_dir / "jobs" / id / "checkpoints";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    bool found = false;
    while (!found && std::chrono::steady_clock::now() < deadline) {
      std::error_code ec;
      for (const auto& e : std::filesystem::directory_iterator(checkpoints, ec))
        if (e.path().extension() == ".gfck") found = true;
      if (!found) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_TRUE(found) << "no checkpoint in " << checkpoints << "\n" << d.output();
    const json before = get_job(d.port(), id);
    ASSERT_EQ(before["status"], "running") << "the job must still be running when it is killed";
    checkpoint_T = before["progress"]["T"].get<double>();
    d.stop(SIGKILL);
  }
  Daemon restarted(daemon_args(), data_dir);
  ASSERT_NE(restarted.port(), 0) << restarted.output();
  EXPECT_NE(restarted.output().find("queued again"), std::string::npos) << restarted.output();
  const json job = wait_for(restarted.port(), id, finished);
  ::unsetenv("GRAINFLOW_CHECKPOINT_INTERVAL_S");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  ASSERT_TRUE(job["summary"]["resumed_from_T"].is_number())
      << "the job resumed from its checkpoint, not T = 0: " << job["summary"].dump();
  EXPECT_GT(job["summary"]["resumed_from_T"].get<double>(), 0.0);
  EXPECT_LT(job["summary"]["resumed_from_T"].get<double>(), 4.0);
  EXPECT_GT(checkpoint_T, 0.0);
  EXPECT_EQ(daemon_series(restarted.port(), id), local_series(job["spec"], "b.h5"))
      << "the resumed run equals an uninterrupted run";
  EXPECT_FALSE(std::filesystem::exists(data_dir / "jobs" / id / "result.h5.partial"));
  EXPECT_FALSE(std::filesystem::exists(data_dir / "jobs" / id / "checkpoints"))
      << "a finished job's checkpoints are removed";
  EXPECT_EQ(restarted.stop(), 0);
  std::filesystem::remove_all(data_dir);
}

}  // namespace
