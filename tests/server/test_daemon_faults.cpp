// grainflowd under faults and retries, with real jobs: a data directory that fills during a job (a small
// tmpfs), the spec's checkpoint interval and the removal of a cancelled job's checkpoints, and the
// Idempotency-Key of a retried POST sent as raw bytes.
#include <sys/mount.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <functional>

#include "daemon_process.hpp"

namespace {

using namespace grainflow_test;
using nlohmann::json;
namespace http = boost::beast::http;

const std::string cache = GRAINFLOW_TEST_CACHE;  // packings shared with the other tiny-run tests

std::vector<std::string> daemon_args(std::vector<std::string> more = {}) {
  std::vector<std::string> args = {"--workers", "1", "--threads-per-job", "2", "--packing-cache", cache};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

json get_json(unsigned short port, const std::string& target) {
  const Reply r = request_once(port, http::verb::get, target);
  EXPECT_EQ(r.status, 200u) << target << ": " << r.body;
  return json::parse(r.body, nullptr, false);
}

json wait_for(unsigned short port, const std::string& id, const std::function<bool(const json&)>& done,
              double timeout_s = 300) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  json job;
  while (std::chrono::steady_clock::now() < deadline) {
    job = get_json(port, "/api/v1/jobs/" + id);
    if (done(job)) return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ADD_FAILURE() << "timed out waiting for job " << id << ": " << job.dump();
  return job;
}

bool finished(const json& job) {
  const auto s = job.value("status", "");
  return s == "succeeded" || s == "failed" || s == "cancelled";
}

bool collapsing(const json& job) {
  return finished(job) || (job["status"] == "running" && job["progress"].is_object() &&
                           job["progress"]["phase"] == "collapse");
}

std::string submit(unsigned short port, const std::string& body, unsigned expected = 201) {
  const Reply r = request_once(port, http::verb::post, "/api/v1/jobs", body);
  EXPECT_EQ(r.status, expected) << r.body;
  return json::parse(r.body, nullptr, false).value("id", "");
}

bool has_checkpoint(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".gfck") return true;
  return false;
}

// A tmpfs of `megabytes` at a fresh directory, unmounted (and removed) at the end of the scope.
class SmallDisk {
 public:
  explicit SmallDisk(int megabytes)
      : dir_(std::filesystem::temp_directory_path() /
             ("grainflowd-small-disk-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    const std::string options = "size=" + std::to_string(megabytes) + "m";
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, options.c_str()) == 0)
      mounted_ = true;
    else
      error_ = std::strerror(errno);
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }
  const std::filesystem::path& dir() const { return dir_; }

  // Writes `file` until the filesystem is full; returns the bytes written.
  std::uintmax_t fill(const std::filesystem::path& file) const {
    std::FILE* f = std::fopen(file.c_str(), "wb");
    if (!f) return 0;
    const std::string chunk(64 * 1024, 'f');
    std::uintmax_t written = 0;
    for (;;) {
      const std::size_t n = std::fwrite(chunk.data(), 1, chunk.size(), f);
      written += n;
      if (n < chunk.size() || std::fflush(f) != 0) break;
    }
    std::fclose(f);
    return written;
  }

 private:
  std::filesystem::path dir_;
  bool mounted_ = false;
  std::string error_;
};

// The data directory fills while a job runs: that job fails with a clear error, the daemon keeps serving
// reads and refuses new jobs with 507, the other jobs are kept; after space is freed a restart neither
// requeues the failed job nor loops, and a new job runs.
TEST(DaemonFaults, AFullDataDirectoryFailsTheRunningJobOnlyAndARestartDoesNotLoop) {
  SmallDisk disk(48);
  if (!disk.mounted())
    GTEST_SKIP() << "cannot mount a tmpfs at " << disk.dir() << " (" << disk.error()
                 << "): this test needs root (CAP_SYS_ADMIN)";
  const auto data_dir = disk.dir() / "data";
  const auto filler = disk.dir() / "filler";
  ::unsetenv("GRAINFLOW_CHECKPOINT_INTERVAL_S");
  const auto args = daemon_args({"--min-free-mb", "4", "--max-attempts", "2"});
  std::string kept, victim;
  {
    Daemon d(args, data_dir);
    ASSERT_NE(d.port(), 0) << d.output();
    kept = submit(d.port(), R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 0.3}})");
    ASSERT_EQ(wait_for(d.port(), kept, finished)["status"], "succeeded");

    // A longer job with a checkpoint every second: its writes meet the full disk within a second.
    victim = submit(d.port(), R"({"preset": "D2", "resolution": "tiny",
                                  "set": {"numerics.end_T": 4.0, "output.checkpoint_interval_s": 1}})");
    const json running = wait_for(d.port(), victim, collapsing);
    ASSERT_EQ(running["status"], "running") << "the job must run when the disk fills: " << running.dump();
    const auto filled_at = std::chrono::steady_clock::now();
    const auto written = disk.fill(filler);
    EXPECT_GT(written, 0u);

    const json failed = wait_for(d.port(), victim, finished, 120);
    const double fail_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - filled_at).count();
    EXPECT_EQ(failed["status"], "failed") << failed.dump();
    EXPECT_NE(failed.value("error", "").find("no space left on the data directory's device"),
              std::string::npos)
        << failed.dump();
    EXPECT_EQ(failed["attempts"], 1);
    std::printf("filler %ju bytes; the job failed %.2f s after the disk filled: %s\n", written, fail_s,
                failed.value("error", "").c_str());

    // Still serving: health, lists, the other job's result; new work refused while space is short.
    EXPECT_EQ(request_once(d.port(), http::verb::get, "/healthz").status, 200u);
    const json list = get_json(d.port(), "/api/v1/jobs");
    EXPECT_EQ(list["total"], 2) << list.dump();
    EXPECT_EQ(get_json(d.port(), "/api/v1/jobs/" + kept)["status"], "succeeded");
    EXPECT_EQ(request_once(d.port(), http::verb::get, "/api/v1/jobs/" + kept + "/series").status, 200u);
    const Reply refused =
        request_once(d.port(), http::verb::post, "/api/v1/jobs",
                     R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 0.4}})");
    EXPECT_EQ(refused.status, 507u) << refused.body;
    EXPECT_NE(refused.body.find("--min-free-mb"), std::string::npos) << refused.body;
    EXPECT_NE(refused.body.find("bytes free"), std::string::npos) << refused.body;
    const Reply sweep = request_once(d.port(), http::verb::post, "/api/v1/sweeps",
                                     R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": [1, 2]})");
    EXPECT_EQ(sweep.status, 507u) << sweep.body;
    EXPECT_EQ(request_once(d.port(), http::verb::post, "/api/v1/jobs?dry_run=1",
                           R"({"preset": "D1", "resolution": "tiny"})")
                  .status,
              200u)
        << "a dry run writes nothing";
    std::printf("statuses while full: POST /jobs %u, POST /sweeps %u\n", refused.status, sweep.status);

    std::filesystem::remove(filler);
    EXPECT_EQ(d.stop(), 0) << "a clean stop, not an abort:\n" << d.output();
  }
  {
    Daemon d(args, data_dir);
    ASSERT_NE(d.port(), 0) << d.output();
    EXPECT_EQ(d.output().find("queued again"), std::string::npos) << d.output();
    std::this_thread::sleep_for(std::chrono::seconds(2));
    const json after = get_json(d.port(), "/api/v1/jobs/" + victim);
    EXPECT_EQ(after["status"], "failed") << after.dump();
    EXPECT_EQ(after["attempts"], 1) << "not started again";
    const std::string fresh =
        submit(d.port(), R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 0.4}})");
    EXPECT_EQ(wait_for(d.port(), fresh, finished)["status"], "succeeded");
    EXPECT_EQ(get_json(d.port(), "/api/v1/jobs")["total"], 3);
    EXPECT_EQ(d.stop(), 0) << d.output();
  }
}

// A job killed with its process again and again is not requeued forever: after --max-attempts starts it
// fails with an error that says so.
TEST(DaemonFaults, AJobWhoseProcessDiesEachTimeFailsAfterItsRetryBudget) {
  const auto data_dir =
      std::filesystem::temp_directory_path() / ("grainflowd-attempts-" + std::to_string(::getpid()));
  std::filesystem::remove_all(data_dir);
  const auto args = daemon_args({"--max-attempts", "1"});
  std::string id;
  {
    Daemon d(args, data_dir);
    ASSERT_NE(d.port(), 0) << d.output();
    id = submit(d.port(), R"({"preset": "D2", "resolution": "tiny", "set": {"numerics.end_T": 3.5}})");
    const json running = wait_for(d.port(), id, collapsing);
    ASSERT_EQ(running["status"], "running") << running.dump();
    d.stop(SIGKILL);
  }
  Daemon d(args, data_dir);
  ASSERT_NE(d.port(), 0) << d.output();
  const json job = get_json(d.port(), "/api/v1/jobs/" + id);
  EXPECT_EQ(job["status"], "failed") << job.dump();
  EXPECT_NE(job.value("error", "").find("started 1 times without finishing"), std::string::npos)
      << job.dump();
  EXPECT_EQ(job["attempts"], 1);
  EXPECT_EQ(d.stop(), 0);
  std::filesystem::remove_all(data_dir);
}

// output.checkpoint_interval_s of the spec sets the checkpoint interval (no environment variable), and
// cancelling the job removes its checkpoints while the partial result stays.
TEST(DaemonFaults, TheSpecsCheckpointIntervalIsUsedAndCancelRemovesTheCheckpoints) {
  ::unsetenv("GRAINFLOW_CHECKPOINT_INTERVAL_S");
  const auto data_dir =
      std::filesystem::temp_directory_path() / ("grainflowd-ckpt-" + std::to_string(::getpid()));
  std::filesystem::remove_all(data_dir);
  Daemon d(daemon_args(), data_dir);
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string id = submit(d.port(), R"({"preset": "D2", "resolution": "tiny",
                                "set": {"numerics.end_T": 4.0, "output.checkpoint_interval_s": 1}})");
  ASSERT_EQ(wait_for(d.port(), id, collapsing)["status"], "running");
  const auto checkpoints = data_dir / "jobs" / id / "checkpoints";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!has_checkpoint(checkpoints) && std::chrono::steady_clock::now() < deadline &&
         get_json(d.port(), "/api/v1/jobs/" + id)["status"] == "running")
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(has_checkpoint(checkpoints)) << "no checkpoint a few seconds into the run with a 1 s interval";
  EXPECT_EQ(request_once(d.port(), http::verb::post, "/api/v1/jobs/" + id + "/cancel").status, 202u);
  const json job = wait_for(d.port(), id, finished, 30);
  EXPECT_EQ(job["status"], "cancelled") << job.dump();
  EXPECT_FALSE(std::filesystem::exists(checkpoints)) << "a cancelled job is never resumed";
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/series").status, 200u)
      << "the partial result stays";
  EXPECT_EQ(d.stop(), 0);
  std::filesystem::remove_all(data_dir);
}

// Sends `raw` as it is on a new connection and reads one response.
http::response<http::string_body> send_raw(unsigned short port, const std::string& raw) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  asio::write(stream, asio::buffer(raw));
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  return res;
}

std::string post_bytes(const std::string& target, const std::string& key, const std::string& body) {
  return "POST " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n" +
         (key.empty() ? "" : "Idempotency-Key: " + key + "\r\n") +
         "Content-Length: " + std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
}

// A POST retried with its Idempotency-Key gets the first job or sweep back; the key with another body is
// refused; a malformed key is refused; a twin of a queued job attaches to it.
TEST(DaemonFaults, RetriedPostsWithAnIdempotencyKeyCreateOneJobOrSweep) {
  Daemon d(daemon_args());
  ASSERT_NE(d.port(), 0) << d.output();
  // A long first job keeps the worker busy, so that the next ones stay queued.
  const std::string busy =
      submit(d.port(), R"({"preset": "D2", "resolution": "tiny", "set": {"numerics.end_T": 4.0}})");
  const std::string body = R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 0.35}})";
  const auto first = send_raw(d.port(), post_bytes("/api/v1/jobs", "retry-key-1", body));
  ASSERT_EQ(first.result_int(), 201) << first.body();
  const std::string id = json::parse(first.body())["id"];
  const auto again = send_raw(d.port(), post_bytes("/api/v1/jobs", "retry-key-1", body));
  EXPECT_EQ(again.result_int(), 200) << again.body();
  EXPECT_EQ(json::parse(again.body())["id"], id);
  EXPECT_EQ(json::parse(again.body())["replayed"], true);
  EXPECT_EQ(again["Idempotent-Replayed"], "true");
  const auto other = send_raw(
      d.port(), post_bytes("/api/v1/jobs", "retry-key-1", R"({"preset": "D1", "resolution": "tiny"})"));
  EXPECT_EQ(other.result_int(), 422) << other.body();
  EXPECT_NE(other.body().find("Idempotency-Key"), std::string::npos) << other.body();
  const auto long_key = send_raw(d.port(), post_bytes("/api/v1/jobs", std::string(129, 'k'), body));
  EXPECT_EQ(long_key.result_int(), 400) << long_key.body();
  // The same spec without a key: attached to the queued twin, not a second job.
  const auto twin = send_raw(d.port(), post_bytes("/api/v1/jobs", "", body));
  EXPECT_EQ(twin.result_int(), 200) << twin.body();
  EXPECT_EQ(json::parse(twin.body())["id"], id);
  EXPECT_EQ(json::parse(twin.body())["attached"], true);

  const std::string sweep_body = R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": [0.7, 1.3],
                                     "set": {"numerics.end_T": 0.3}})";
  const auto s1 = send_raw(d.port(), post_bytes("/api/v1/sweeps", "sweep-key-1", sweep_body));
  ASSERT_EQ(s1.result_int(), 201) << s1.body();
  const auto s2 = send_raw(d.port(), post_bytes("/api/v1/sweeps", "sweep-key-1", sweep_body));
  EXPECT_EQ(s2.result_int(), 200) << s2.body();
  EXPECT_EQ(json::parse(s2.body())["id"], json::parse(s1.body())["id"]);
  EXPECT_EQ(json::parse(s2.body())["jobs"], json::parse(s1.body())["jobs"]);
  EXPECT_EQ(get_json(d.port(), "/api/v1/jobs")["total"], 4) << "busy, the job and the sweep's two";
  EXPECT_EQ(request_once(d.port(), http::verb::post, "/api/v1/jobs/" + busy + "/cancel").status, 202u);
  EXPECT_EQ(d.stop(), 0);
}

}  // namespace
