// grainflowd's live events and result routes over real sockets: a tiny job followed to its end, the
// all-jobs stream, snapshots/profiles against the HDF5 file, byte ranges, the disk quota with the example
// config file, the stream limit, and a slow event reader that is dropped without hurting the others.
#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "daemon_process.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "sse_client.hpp"

namespace {

using namespace grainflow_test;
using nlohmann::json;

const std::string cache = GRAINFLOW_TEST_CACHE;

int status_rank(const std::string& s) {
  return s == "queued" ? 0 : s == "running" ? 1 : 2;
}

std::string submit(unsigned short port, const std::string& target, const std::string& body) {
  const Reply r = request_once(port, http::verb::post, target, body);
  EXPECT_EQ(r.status, 201u) << r.body;
  return json::parse(r.body).value("id", "");
}

double metric(unsigned short port, const std::string& name) {
  const std::string text = request_once(port, http::verb::get, "/metrics").body;
  const auto at = text.find("\n" + name + " ");
  return at == std::string::npos ? -1.0 : std::stod(text.substr(at + name.size() + 2));
}

struct RangeReply {
  unsigned status;
  std::string body, content_range;
};
RangeReply get_range(unsigned short port, const std::string& target, const std::string& range) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req{http::verb::get, target, 11};
  req.set(http::field::host, "127.0.0.1");
  req.set(http::field::range, range);
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(256u << 20);
  http::read(stream, buffer, parser);
  auto res = parser.release();
  return {res.result_int(), res.body(), std::string(res[http::field::content_range])};
}

TEST(DaemonEvents, FollowATinyJobToItsEndThenItsResults) {
  const auto data_dir =
      std::filesystem::temp_directory_path() / ("grainflowd-events-" + std::to_string(::getpid()));
  std::filesystem::remove_all(data_dir);
  std::string id, other;
  {
    Daemon d({"--workers", "1", "--threads-per-job", "2", "--packing-cache", cache, "--sse-keepalive", "1"},
             data_dir);
    ASSERT_NE(d.port(), 0) << d.output();
    SseClient all(d.port(), "/api/v1/events");
    ASSERT_EQ(all.read_head(), 200u);
    EXPECT_NE(all.head().find("Content-Type: text/event-stream"), std::string::npos) << all.head();
    EXPECT_NE(all.head().find("Cache-Control: no-cache"), std::string::npos) << all.head();
    const std::string body =
        R"({"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 0.6, "output.snapshot_interval_T": 0.25}})";
    id = submit(d.port(), "/api/v1/jobs", body);
    other = submit(d.port(), "/api/v1/jobs?force=1", body);  // queued behind the first, then cancelled
    EXPECT_EQ(request_once(d.port(), http::verb::post, "/api/v1/jobs/" + other + "/cancel").status, 202u);

    SseClient one(d.port(), "/api/v1/jobs/" + id + "/events");
    ASSERT_EQ(one.read_head(), 200u);
    EXPECT_TRUE(one.read_events({}, 600)) << "the job's stream ends after its terminal event";
    ASSERT_FALSE(one.events().empty());
    for (std::size_t i = 0; i < one.events().size(); ++i) {
      EXPECT_EQ(one.events()[i]["id"], id);
      if (i == 0) continue;
      EXPECT_GT(one.ids()[i], one.ids()[i - 1]);
      EXPECT_GE(status_rank(one.events()[i]["status"]), status_rank(one.events()[i - 1]["status"]));
    }
    EXPECT_EQ(one.events().back()["status"], "succeeded") << one.events().back().dump();
    EXPECT_GE(one.events().size(), 2u);  // at least running (or queued) and succeeded

    // The all-jobs stream saw both jobs to their terminal states, in order, and stays open.
    EXPECT_FALSE(all.read_events(
        [&](const std::vector<json>& e) {
          return std::any_of(e.begin(), e.end(),
                             [&](const json& j) { return j["id"] == id && j["status"] == "succeeded"; });
        },
        30));
    std::map<std::string, std::string> last;
    for (const auto& e : all.events()) last[e["id"]] = e["status"];
    EXPECT_EQ(last[id], "succeeded");
    EXPECT_EQ(last[other], "cancelled");
    EXPECT_FALSE(all.closed());
    all.read_events({}, 1.5);
    EXPECT_GE(all.keepalives(), 1u);

    // A finished job's stream: its one terminal event, then the end.
    SseClient done(d.port(), "/api/v1/jobs/" + id + "/events");
    ASSERT_EQ(done.read_head(), 200u);
    EXPECT_TRUE(done.read_events({}, 10));
    ASSERT_EQ(done.events().size(), 1u);
    EXPECT_EQ(done.events()[0]["status"], "succeeded");

    // Snapshots and profiles agree with the HDF5 file.
    const auto file = data_dir / "jobs" / id / "result.h5";
    grainflow::io::ResultReader reader(file);
    const json list =
        json::parse(request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/snapshots").body);
    ASSERT_EQ(list["snapshots"].size(), reader.snapshot_count());
    ASSERT_GE(reader.snapshot_count(), 2u);
    const std::size_t k = reader.snapshot_count() - 1;
    std::vector<std::size_t> dims;
    const auto position = reader.dataset("snapshots/" + std::to_string(k) + "/particles/position", &dims);
    const auto strip = reader.dataset("snapshots/" + std::to_string(k) + "/particles/strip");
    EXPECT_EQ(list["snapshots"][k]["grains"], dims[0]);
    const json snap = json::parse(
        request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/snapshots/" + std::to_string(k))
            .body);
    EXPECT_EQ(snap["index"], k);
    EXPECT_EQ(snap["T"], list["snapshots"][k]["T"]);
    ASSERT_EQ(snap["x"].size(), dims[0]);
    for (std::size_t i = 0; i < dims[0]; ++i) {
      EXPECT_NEAR(snap["x"][i].get<double>(), position[3 * i], 5.0001e-7);
      EXPECT_NEAR(snap["z"][i].get<double>(), position[3 * i + 2], 5.0001e-7);
      EXPECT_EQ(snap["color"][i].get<double>(), strip[i]);
    }
    EXPECT_TRUE(snap["water_level"].is_null());  // a dry collapse
    const json profiles =
        json::parse(request_once(d.port(), http::verb::get, "/api/v1/jobs/" + id + "/profiles").body);
    std::vector<std::size_t> h_dims;
    const auto h = reader.dataset("profiles/h", &h_dims);
    ASSERT_EQ(profiles["profiles"].size(), h_dims[0]);
    ASSERT_EQ(profiles["x"].size(), h_dims[1]);
    const std::size_t row = h_dims[0] - 1;
    for (std::size_t b = 0; b < h_dims[1]; ++b)
      EXPECT_NEAR(profiles["profiles"][row]["h"][b].get<double>(), h[row * h_dims[1] + b], 5.0001e-7);

    // Byte ranges: three slices put together are the file; past the end is 416.
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string target = "/api/v1/jobs/" + id + "/result.h5";
    const std::size_t third = bytes.size() / 3;
    const auto a = get_range(d.port(), target, "bytes=0-" + std::to_string(third - 1));
    const auto b =
        get_range(d.port(), target, "bytes=" + std::to_string(third) + "-" + std::to_string(2 * third - 1));
    const auto c = get_range(d.port(), target, "bytes=" + std::to_string(2 * third) + "-");
    EXPECT_EQ(a.status, 206u);
    EXPECT_EQ(c.content_range, "bytes " + std::to_string(2 * third) + "-" + std::to_string(bytes.size() - 1) +
                                   "/" + std::to_string(bytes.size()));
    EXPECT_TRUE(a.body + b.body + c.body == bytes);
    const auto past = get_range(d.port(), target, "bytes=" + std::to_string(bytes.size()) + "-");
    EXPECT_EQ(past.status, 416u);
    EXPECT_EQ(past.content_range, "bytes */" + std::to_string(bytes.size()));
    EXPECT_EQ(d.stop(), 0);
  }
  // The example config file is accepted; a quota below the results' size refuses new jobs with 507.
  Daemon q({"--config", std::string(GRAINFLOW_SOURCE_DIR) + "/deploy/grainflowd.conf.example",
            "--disk-quota-gb", "0.000001", "--packing-cache", cache},
           data_dir);
  ASSERT_NE(q.port(), 0) << q.output();
  const Reply refused = request_once(q.port(), http::verb::post, "/api/v1/jobs",
                                     R"({"preset": "D1", "resolution": "tiny", "set": {"column.l0": 0.05}})");
  EXPECT_EQ(refused.status, 507u);
  EXPECT_NE(refused.body.find("--disk-quota-gb"), std::string::npos) << refused.body;
  EXPECT_GT(metric(q.port(), "grainflow_disk_used_bytes"), 1000.0);
  EXPECT_EQ(metric(q.port(), "grainflow_disk_quota_bytes"), 1000.0);
  EXPECT_EQ(q.stop(), 0);
  std::filesystem::remove_all(data_dir);
}

TEST(DaemonEvents, StreamLimitAndASlowReaderIsDroppedWithoutHurtingOthers) {
  Daemon d({"--workers", "1", "--threads-per-job", "1", "--packing-cache", cache, "--max-streams", "3",
            "--stream-queue-bytes", "262144", "--read-timeout", "2", "--max-queued", "100000"});
  ASSERT_NE(d.port(), 0) << d.output();
  SseClient fast(d.port(), "/api/v1/events");
  SseClient slow(d.port(), "/api/v1/events", 4096);  // never read after its head
  ASSERT_EQ(fast.read_head(), 200u);
  // The slow stream is one of the three once its head has come: without waiting for it, a loaded machine may
  // admit the fourth stream before the server has read the slow one's request.
  ASSERT_EQ(slow.read_head(), 200u);
  {
    SseClient third(d.port(), "/api/v1/events");
    ASSERT_EQ(third.read_head(), 200u);
    SseClient fourth(d.port(), "/api/v1/events");
    EXPECT_EQ(fourth.read_head(), 503u);
    EXPECT_NE(fourth.body().find("--max-streams"), std::string::npos) << fourth.head() << fourth.body();
  }
  // The closed stream's place is free again once the server has seen the client leave.
  unsigned status = 0;
  for (int attempt = 0; attempt < 20 && status != 200; ++attempt) {
    SseClient again(d.port(), "/api/v1/events");
    status = again.read_head();
    if (status != 200) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(status, 200u);

  // A burst of 2000 queued jobs (10 sweeps of 200): about a megabyte of events, far more than the slow
  // reader's queue (256 KiB) and socket buffers (a 64 KiB send buffer) hold, while each sweep's burst
  // (~150 kB) fits in them, so the fast reader, reading in its own thread, keeps up even on a loaded machine.
  std::set<std::string> seen;
  std::thread reader([&] {
    fast.read_events(
        [&](const std::vector<json>& events) {
          for (const auto& e : events) seen.insert(e["id"].get<std::string>());
          return seen.size() >= 2000;
        },
        60);
  });
  const std::string sweep =
      R"({"preset": "D1", "resolution": "tiny", "aspect_ratios": {"from": 0.5, "to": 2.0, "count": 100}, "seeds": 2})";
  for (int i = 0; i < 10; ++i) {
    const Reply r = request_once(d.port(), http::verb::post, "/api/v1/sweeps", sweep);
    EXPECT_EQ(r.status, 201u) << r.body;
  }
  reader.join();
  EXPECT_GE(seen.size(), 2000u) << "the fast reader gets every job";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (metric(d.port(), "grainflow_event_streams_dropped_total") < 1.0 &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(metric(d.port(), "grainflow_event_streams_dropped_total"), 1.0);
  EXPECT_FALSE(fast.closed());
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/healthz").status, 200u);
}

}  // namespace
