// Hostile and malformed requests sent as real bytes to a real grainflowd: none may crash it, bypass a
// limit or get a 5xx for a fault of the client. Each test ends by checking that the daemon still serves.
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <cerrno>
#include <fstream>
#include <sstream>

#include "daemon_process.hpp"

namespace {

using namespace grainflow_test;

// Sends raw bytes on a fresh connection and returns everything the daemon writes until it closes (or
// `timeout_s` passes).
// A connection to the daemon within `timeout` (the kernel's backlog of a daemon that no longer accepts
// would otherwise hold a blocking connect for minutes); nullptr when it does not complete.
std::unique_ptr<tcp::socket> connect_within(asio::io_context& io, unsigned short port,
                                            std::chrono::milliseconds timeout = std::chrono::seconds(2)) {
  auto socket = std::make_unique<tcp::socket>(io);
  beast::error_code result = asio::error::timed_out;
  socket->async_connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port),
                        [&](beast::error_code ec) { result = ec; });
  io.restart();
  io.run_for(timeout);
  if (result) {
    beast::error_code ignored;
    socket->close(ignored);
    io.restart();
    io.run_for(std::chrono::milliseconds(10));  // completes the cancelled operation
    return nullptr;
  }
  return socket;
}

// Sends raw bytes on a fresh connection and returns everything the daemon writes until it closes (or
// `timeout_s` passes).
std::string raw_exchange(unsigned short port, const std::string& bytes, int timeout_s = 10) {
  asio::io_context io;
  auto socket = connect_within(io, port);
  if (!socket) return "";
  // Blocking reads with a receive timeout: a daemon that no longer answers must fail the test, not hang it.
  const timeval timeout{1, 0};
  ::setsockopt(socket->native_handle(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(socket->native_handle(), SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  // Plain send/recv: asio's blocking calls poll without a timeout and ignore SO_RCVTIMEO.
  const int fd = socket->native_handle();
  for (std::size_t sent = 0; sent < bytes.size();) {
    const ssize_t n = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  std::string reply;
  char buffer[4096];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) continue;  // the 1 s timeout
    if (n <= 0) break;
    reply.append(buffer, static_cast<std::size_t>(n));
  }
  return reply;
}

unsigned status_of(const std::string& reply) {
  if (reply.rfind("HTTP/1.1 ", 0) != 0 || reply.size() < 12) return 0;
  return static_cast<unsigned>(std::stoi(reply.substr(9, 3)));
}

bool serving(unsigned short port) {
  try {
    return status_of(raw_exchange(port, "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
                                  5)) == 200u;
  } catch (const std::exception&) {
    return false;
  }
}

std::string post_raw(const std::string& target, const std::string& body,
                     const std::string& content_type = "application/json", const std::string& extra = "") {
  return "POST " + target + " HTTP/1.1\r\nHost: x\r\nContent-Type: " + content_type +
         "\r\nConnection: close\r\n" + extra + "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" +
         body;
}

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("grainflowd-hostile-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path token_file(const std::filesystem::path& dir) {
  const auto path = dir / "token";
  std::ofstream(path) << "0123456789abcdef0123\n";
  return path;
}

// A chunked request whose trailer field is 64 KiB long: Beast throws std::length_error for a field of
// 65 534 bytes or more, and the trailer is not covered by the header limit. The daemon used to abort, on
// any route and before the token is checked.
TEST(DaemonHostileInput, A64KiBTrailerIsRefusedBeforeAuthenticationAndTheDaemonLives) {
  const auto dir = fresh_dir("trailer");
  Daemon d({"--token-file", token_file(dir).string()});
  ASSERT_NE(d.port(), 0) << d.output();
  for (const std::string target : {"/healthz", "/api/v1/jobs"}) {
    const std::string request =
        "GET " + target +
        " HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n0\r\nX-T: " + std::string(65535, 't') +
        "\r\n\r\n";
    const std::string reply = raw_exchange(d.port(), request);
    const unsigned status = status_of(reply);
    EXPECT_TRUE(status == 431u || status == 413u) << target << ": " << reply.substr(0, 300);
    EXPECT_TRUE(serving(d.port())) << d.output();
  }
  // Many trailer fields, each under the field limit, are bounded by the message limit (413/431).
  std::string many = "GET /healthz HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n";
  for (int i = 0; i < 200; ++i) many += "X-" + std::to_string(i) + ": " + std::string(8000, 'a') + "\r\n";
  many += "\r\n";
  const unsigned status = status_of(raw_exchange(d.port(), many));
  EXPECT_TRUE(status == 431u || status == 413u) << status;
  EXPECT_TRUE(serving(d.port())) << d.output();
  std::filesystem::remove_all(dir);
}

// 100 000 levels of nesting (200 KB, under the body limit) overflowed the stack in the code that quotes
// the document in its error message.
TEST(DaemonHostileInput, DeeplyNestedJsonIs400NamingTheLimit) {
  Daemon d({});
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string deep = "{\"preset\":" + std::string(100000, '[') + std::string(100000, ']') + "}";
  for (const std::string target : {"/api/v1/jobs?dry_run=1", "/api/v1/jobs", "/api/v1/sweeps?dry_run=1"}) {
    const std::string reply = raw_exchange(d.port(), post_raw(target, deep));
    EXPECT_EQ(status_of(reply), 400u) << target << ": " << reply.substr(0, 300);
    EXPECT_NE(reply.find("64 levels"), std::string::npos) << reply.substr(0, 400);
    ASSERT_TRUE(serving(d.port())) << d.output();
  }
  // 64 levels are still read (and then refused for what they hold, not for their depth).
  const std::string at_limit = "{\"preset\":" + std::string(63, '[') + std::string(63, ']') + "}";
  const std::string reply = raw_exchange(d.port(), post_raw("/api/v1/jobs?dry_run=1", at_limit));
  EXPECT_EQ(status_of(reply), 400u);
  EXPECT_EQ(reply.find("64 levels"), std::string::npos) << reply.substr(0, 400);
}

// Derived counts overflowed int64 and wrapped negative, under every limit: 201 for a job that could never
// end. Each is now refused with the field that causes it.
TEST(DaemonHostileInput, CountsThatOverflowAreRefusedNotQueued) {
  Daemon d({});
  ASSERT_NE(d.port(), 0) << d.output();
  struct Case {
    std::string body, field;
  };
  const std::vector<Case> cases = {
      {R"({"preset":"dam_break","set":{"numerics.cell_size":1e-15}})", "numerics.cell_size"},
      {R"({"preset":"D1","resolution":"tiny","set":{"numerics.dem_dt":1e-300}})", "numerics.dem_dt"},
      {R"({"preset":"D1","resolution":"tiny","set":{"numerics.dem_dt_rayleigh_fraction":1e-300}})",
       "numerics.dem_dt_rayleigh_fraction"},
      {R"({"preset":"S1","resolution":"tiny","set":{"numerics.coupling_interval":1e-300}})",
       "numerics.coupling_interval"},
      {R"({"preset":"D1","resolution":"tiny","set":{"output.snapshot_interval_T":1e-300}})",
       "output.snapshot_interval_T"},
      {R"({"preset":"D1","resolution":"tiny","set":{"output.series_interval_T":1e-300}})",
       "output.series_interval_T"},
      {R"({"preset":"D1","set":{"grains.diameter":1e-300}})", "grains.diameter"},
  };
  for (const auto& c : cases) {
    const Reply reply = request_once(d.port(), http::verb::post, "/api/v1/jobs", c.body);
    EXPECT_EQ(reply.status, 400u) << c.body << " -> " << reply.body;
    EXPECT_NE(reply.body.find("\"field\":\"" + c.field + "\""), std::string::npos)
        << c.body << " -> " << reply.body;
  }
  const Reply list = request_once(d.port(), http::verb::get, "/api/v1/jobs");
  EXPECT_EQ(nlohmann::json::parse(list.body)["total"], 0) << list.body;
}

// "/api/v1/jobs/", "//api/v1/jobs" and "/api/v1//jobs" routed like /api/v1/jobs but escaped the quota
// check, which compared the exact text. Only the canonical spelling reaches a route now.
TEST(DaemonHostileInput, NoOtherSpellingOfAPathGetsPastTheQuota) {
  const auto dir = fresh_dir("quota");
  std::filesystem::create_directories(dir / "jobs" / "filler");
  std::ofstream(dir / "jobs" / "filler" / "result.h5") << std::string(20000, 'x');
  Daemon d({"--disk-quota-gb", "0.00001"}, dir);  // 10 kB, already exceeded
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string body = R"({"preset":"D1","resolution":"tiny"})";
  EXPECT_EQ(request_once(d.port(), http::verb::post, "/api/v1/jobs", body).status, 507u);
  for (const std::string target :
       {"/api/v1/jobs/", "//api/v1/jobs", "/api/v1//jobs", "/api/v1/./jobs", "/api/v1/jobs/.",
        "/api/v1/x/../jobs", "/api/v1/sweeps/", "//api/v1/sweeps"}) {
    const Reply reply = request_once(d.port(), http::verb::post, target, body);
    EXPECT_EQ(reply.status, 400u) << target << " -> " << reply.body;
  }
  // Escapes are not decoded: they spell no other resource.
  for (const std::string target : {"/api/v1/%6aobs", "/api/v1/jobs%2F", "/api%2Fv1/jobs"})
    EXPECT_EQ(request_once(d.port(), http::verb::post, target, body).status, 404u) << target;
  const Reply list = request_once(d.port(), http::verb::get, "/api/v1/jobs");
  EXPECT_EQ(list.status, 200u);
  EXPECT_EQ(nlohmann::json::parse(list.body)["total"], 0) << list.body;
  d.stop();
  std::filesystem::remove_all(dir);
}

// Client faults that came back as 500: invalid UTF-8 echoed into a message (nlohmann's dump threw), and
// numbers beyond the double range.
TEST(DaemonHostileInput, ClientFaultsAre400Not500) {
  Daemon d({});
  ASSERT_NE(d.port(), 0) << d.output();
  const Reply utf8_query = request_once(d.port(), http::verb::get, "/api/v1/jobs?status=%ff%fe");
  EXPECT_EQ(utf8_query.status, 400u) << utf8_query.body;
  EXPECT_TRUE(nlohmann::json::accept(utf8_query.body)) << utf8_query.body;
  EXPECT_NE(utf8_query.body.find("status"), std::string::npos);
  const Reply utf8_number = request_once(d.port(), http::verb::get, "/api/v1/jobs?limit=%c3%28");
  EXPECT_EQ(utf8_number.status, 400u) << utf8_number.body;
  const Reply huge = request_once(d.port(), http::verb::post, "/api/v1/jobs?dry_run=1",
                                  R"({"preset":"D1","set":{"column.l0":1e400}})");
  EXPECT_EQ(huge.status, 400u) << huge.body;
  EXPECT_NE(huge.body.find("range of a double"), std::string::npos) << huge.body;
  const Reply bad_utf8_body =
      request_once(d.port(), http::verb::post, "/api/v1/jobs?dry_run=1", "{\"preset\":\"D1\xff\"}");
  EXPECT_EQ(bad_utf8_body.status, 400u) << bad_utf8_body.body;
  EXPECT_TRUE(serving(d.port()));
}

// Media types are case-insensitive; transfer and content codings that are not implemented are refused
// instead of the body being read as plain JSON.
TEST(DaemonHostileInput, MediaTypesAndCodings) {
  Daemon d({});
  ASSERT_NE(d.port(), 0) << d.output();
  const std::string spec = R"({"preset":"D1","resolution":"tiny"})";
  EXPECT_EQ(status_of(raw_exchange(d.port(), post_raw("/api/v1/jobs?dry_run=1", spec, "APPLICATION/JSON"))),
            200u);
  EXPECT_EQ(status_of(raw_exchange(
                d.port(), post_raw("/api/v1/jobs?dry_run=1", spec, "Application/Json; charset=UTF-8"))),
            200u);
  EXPECT_EQ(status_of(raw_exchange(d.port(), post_raw("/api/v1/jobs?dry_run=1", spec, "text/plain"))), 415u);
  const std::string chunk = (std::ostringstream() << std::hex << spec.size()).str();
  const std::string chunked_body = chunk + "\r\n" + spec + "\r\n0\r\n\r\n";
  auto chunked = [&](const std::string& coding) {
    return "POST /api/v1/jobs?dry_run=1 HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
           "Connection: close\r\nTransfer-Encoding: " +
           coding + "\r\n\r\n" + chunked_body;
  };
  EXPECT_EQ(status_of(raw_exchange(d.port(), chunked("chunked"))), 200u);
  EXPECT_EQ(status_of(raw_exchange(d.port(), chunked("gzip, chunked"))), 501u);
  EXPECT_EQ(status_of(raw_exchange(d.port(), chunked("deflate,chunked"))), 501u);
  EXPECT_EQ(status_of(raw_exchange(d.port(), post_raw("/api/v1/jobs?dry_run=1", spec, "application/json",
                                                      "Content-Encoding: gzip\r\n"))),
            415u);
  const std::string both =
      "POST /api/v1/jobs?dry_run=1 HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
      "Content-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n" +
      chunked_body;
  EXPECT_EQ(status_of(raw_exchange(d.port(), both)), 400u);
  EXPECT_TRUE(serving(d.port()));
}

// Linux user+system CPU seconds of a process.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(stat.substr(stat.rfind(')') + 2));
  std::string field;
  double ticks = 0.0;
  for (int i = 3; i <= 15 && fields >> field; ++i)
    if (i == 14 || i == 15) ticks += std::stod(field);
  return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// With the descriptor limit reached, the accept loop spun a whole core and logged "Too many open files"
// tens of thousands of times a second. Connections are now capped under the descriptor limit: one over
// the cap gets 503 at once, the daemon stays idle, and it serves again when connections close.
TEST(DaemonHostileInput, ConnectionsBeyondTheCapGet503WithoutSpinning) {
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &saved), 0);
  rlimit low = saved;
  low.rlim_cur = 128;  // inherited by the daemon: about 64 connections at most
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &low), 0);
  Daemon d({"--idle-timeout", "60", "--read-timeout", "60"});  // the default cap, 1000, is lowered
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &saved), 0);
  ASSERT_NE(d.port(), 0) << d.output();
  asio::io_context io;
  std::vector<std::unique_ptr<tcp::socket>> held;
  for (int i = 0; i < 160; ++i)
    if (auto s = connect_within(io, d.port(), std::chrono::milliseconds(500))) held.push_back(std::move(s));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double cpu_before = cpu_seconds(d.pid());
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const double cpu_used = cpu_seconds(d.pid()) - cpu_before;
  EXPECT_LT(cpu_used, 0.5) << "the daemon must not spin while connections are at the cap";
  // A connection over the cap is answered 503 (not left hanging, not reset).
  const std::string reply = raw_exchange(d.port(), "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n", 5);
  EXPECT_EQ(status_of(reply), 503u) << reply;
  held.clear();
  bool back = false;
  for (int i = 0; i < 50 && !back; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    back = serving(d.port());
  }
  EXPECT_TRUE(back);
  EXPECT_EQ(d.stop(), 0);
  EXPECT_LT(d.output_bytes(), 20000u) << d.output().substr(0, 2000);
  EXPECT_NE(d.output().find("lowered to"), std::string::npos) << d.output();
}

}  // namespace
