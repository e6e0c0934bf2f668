// The Slurm executor for real: a single-node slurmctld + slurmd on localhost
// (tests/deploy/slurm_localhost.sh), grainflowd --executor slurm, a three-ratio tiny sweep that must succeed
// with results and summaries in the store, a daemon restart in the middle (re-attaching to the running Slurm
// jobs), and a cancel via scancel. Skips, printing the reason, only where Slurm cannot start here (the script
// exits 77).
#include <cstdio>
#include <cstdlib>

#include "../common/shell_process.hpp"
#include "../server/daemon_process.hpp"

namespace {

using namespace grainflow_test;
using nlohmann::json;
namespace fs = std::filesystem;

const std::string script = std::string(GRAINFLOW_SOURCE_DIR) + "/tests/deploy/slurm_localhost.sh";
const std::string cache = GRAINFLOW_TEST_CACHE;  // packings shared with the other tiny-run tests

struct Shell {
  int code;
  std::string out;
};

Shell shell(const std::string& command) {
  ProcessResult r = run_shell(command + " 2>&1");
  return {r.status, std::move(r.out)};
}

class SlurmLocalhost : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cluster_ = fs::temp_directory_path() / ("grainflow-slurm-" + std::to_string(::getpid()));
    const Shell r = shell("'" + script + "' start '" + cluster_.string() + "'");
    if (r.code == 77) {
      skip_ = r.out;
    } else if (r.code != 0) {
      failure_ = "slurm_localhost.sh start failed (exit " + std::to_string(r.code) + "): " + r.out;
    } else {
      ::setenv("SLURM_CONF", (cluster_ / "slurm.conf").c_str(), 1);  // grainflowd's sbatch/squeue use it
    }
  }
  static void TearDownTestSuite() {
    shell("'" + script + "' stop '" + cluster_.string() + "'");
    fs::remove_all(cluster_);
  }
  void SetUp() override {
    if (!failure_.empty()) FAIL() << failure_;
    if (!skip_.empty()) GTEST_SKIP() << "Slurm cannot start here: " << skip_;
  }

  static std::vector<std::string> daemon_args() {
    return {
        "--executor",        "slurm",       "--threads-per-job", "1",   "--slurm-poll-interval", "0.5",
        "--slurm-grainflow", GRAINFLOW_CLI, "--packing-cache",   cache, "--slurm-time",          "00:10:00"};
  }

  static inline fs::path cluster_;
  static inline std::string skip_, failure_;
};

json get(unsigned short port, const std::string& target) {
  const Reply r = request_once(port, http::verb::get, target);
  EXPECT_EQ(r.status, 200u) << target << ": " << r.body;
  return json::parse(r.body, nullptr, false);
}

json wait_for(unsigned short port, const std::string& target, const std::function<bool(const json&)>& done,
              double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  json body;
  while (std::chrono::steady_clock::now() < deadline) {
    body = get(port, target);
    if (done(body)) return body;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  ADD_FAILURE() << "timed out after " << timeout_s << " s waiting on " << target << ": " << body.dump();
  return body;
}

TEST_F(SlurmLocalhost, ThreeRatioSweepSucceedsThroughSbatchAcrossADaemonRestart) {
  const fs::path data = fs::temp_directory_path() / ("grainflowd-slurm-" + std::to_string(::getpid()));
  fs::remove_all(data);
  std::string sweep_id;
  std::vector<std::string> ids;
  {
    Daemon daemon(daemon_args(), data);
    ASSERT_NE(daemon.port(), 0) << daemon.output();
    ASSERT_NE(daemon.output().find("executor slurm"), std::string::npos) << daemon.output();
    const Reply r =
        request_once(daemon.port(), http::verb::post, "/api/v1/sweeps",
                     R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": [0.5, 1, 1.46]})");
    ASSERT_EQ(r.status, 201u) << r.body;
    const json created = json::parse(r.body);
    sweep_id = created["id"];
    for (const auto& j : created["jobs"])
      ids.push_back(j.is_string() ? j.get<std::string>() : j["id"].get<std::string>());
    ASSERT_EQ(ids.size(), 3u);
    // Wait until a Slurm job reports progress, then stop the daemon: the Slurm jobs go on without it.
    wait_for(
        daemon.port(), "/api/v1/jobs/" + ids[0],
        [](const json& j) { return j["status"] == "running" && j["progress"].is_object(); }, 120);
    EXPECT_EQ(daemon.stop(SIGTERM), 0) << daemon.output();
  }
  for (const auto& id : ids) {
    EXPECT_TRUE(fs::exists(data / "jobs" / id / "slurm_job_id")) << id << " was not submitted with sbatch";
    EXPECT_TRUE(fs::exists(data / "jobs" / id / "spec.json")) << id;
  }

  Daemon daemon(daemon_args(), data);
  ASSERT_NE(daemon.port(), 0) << daemon.output();
  const json sweep = wait_for(
      daemon.port(), "/api/v1/sweeps/" + sweep_id, [](const json& s) { return s["finished"] == s["total"]; },
      300);
  ASSERT_EQ(sweep["table"].size(), 3u) << sweep.dump();
  for (const auto& row : sweep["table"]) {
    EXPECT_EQ(row["status"], "succeeded") << row.dump();
    ASSERT_TRUE(row["final_runout_over_l0"].is_number()) << row.dump();
    EXPECT_GT(row["final_runout_over_l0"].get<double>(), 0.0) << row.dump();
    EXPECT_TRUE(row["final_max_height"].is_number()) << row.dump();
  }
  for (const auto& id : ids) {
    const json job = get(daemon.port(), "/api/v1/jobs/" + id);
    EXPECT_EQ(job["status"], "succeeded") << job.dump();
    EXPECT_TRUE(job["summary"].is_object()) << job.dump();
    EXPECT_TRUE(fs::exists(data / "jobs" / id / "result.h5")) << id;
    const Reply h5 = request_once(daemon.port(), http::verb::get, "/api/v1/jobs/" + id + "/result.h5");
    EXPECT_EQ(h5.status, 200u) << id;
    EXPECT_EQ(h5.body.substr(0, 4), "\x89HDF") << id << ": not an HDF5 file";
    const json series = get(daemon.port(), "/api/v1/jobs/" + id + "/series");
    EXPECT_TRUE(series["series"].is_object() && !series["series"].empty()) << series.dump().substr(0, 300);
  }
  // Runout grows with the aspect ratio (Table 1 trend): the three are distinct runs, not one result reused.
  EXPECT_LT(sweep["table"][0]["final_runout_over_l0"].get<double>(),
            sweep["table"][2]["final_runout_over_l0"].get<double>())
      << sweep["table"].dump();
  EXPECT_EQ(daemon.stop(SIGTERM), 0);
  // The output is read to the end once the daemon has exited.
  EXPECT_NE(daemon.output().find("re-attached to 3 Slurm job(s)"), std::string::npos) << daemon.output();
  fs::remove_all(data);
}

// numerics.ranks = 2: sbatch --ntasks=2, the batch script's srun starting two tasks that join as MPI ranks
// through PMIx (the summary's ranks come from the ranks' communicator, so 2 means they did).
TEST_F(SlurmLocalhost, AJobOnTwoRanksRunsAsATwoTaskSlurmJob) {
  std::vector<std::string> args = daemon_args();
  args.insert(args.end(), {"--max-ranks", "2"});
  Daemon daemon(args);
  ASSERT_NE(daemon.port(), 0) << daemon.output();
  const Reply r = request_once(daemon.port(), http::verb::post, "/api/v1/jobs?force=1",
                               R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.ranks": 2}})");
  ASSERT_EQ(r.status, 201u) << r.body;
  const std::string id = json::parse(r.body)["id"];
  const json job = wait_for(
      daemon.port(), "/api/v1/jobs/" + id,
      [](const json& j) { return j["status"] != "running" && j["status"] != "queued"; }, 300);
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_EQ(job["summary"]["ranks"], 2);
  EXPECT_EQ(job["summary"]["rank_grid"], json::array({2, 1}));
  daemon.stop(SIGTERM);
}

TEST_F(SlurmLocalhost, CancelSendsScancelAndTheJobEndsCancelled) {
  Daemon daemon(daemon_args());
  ASSERT_NE(daemon.port(), 0) << daemon.output();
  // force=1: a finished job with this spec (from the sweep above) would otherwise be returned as is.
  const Reply r = request_once(daemon.port(), http::verb::post, "/api/v1/jobs?force=1",
                               R"({"preset": "D1", "resolution": "tiny"})");
  ASSERT_EQ(r.status, 201u) << r.body;
  const std::string id = json::parse(r.body)["id"];
  wait_for(
      daemon.port(), "/api/v1/jobs/" + id,
      [](const json& j) { return j["status"] == "running" && j["progress"].is_object(); }, 120);
  const auto cancelled_at = std::chrono::steady_clock::now();
  const Reply c = request_once(daemon.port(), http::verb::post, "/api/v1/jobs/" + id + "/cancel");
  EXPECT_LT(c.status, 300u) << c.body;
  const json job = wait_for(
      daemon.port(), "/api/v1/jobs/" + id, [](const json& j) { return j["status"] != "running"; }, 60);
  EXPECT_EQ(job["status"], "cancelled") << job.dump();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - cancelled_at).count();
  std::printf("[ measure  ] Slurm cancel to 'cancelled' in the store: %.1f s\n", seconds);
  const Shell q = shell("squeue -h -o '%i|%T|%j'");
  EXPECT_EQ(q.out.find("grainflow-" + id), std::string::npos) << "still queued in Slurm: " << q.out;
  daemon.stop(SIGTERM);
}

}  // namespace
