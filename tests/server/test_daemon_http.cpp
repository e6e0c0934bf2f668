// grainflowd as a real process on a free loopback port, spoken to over real sockets.
#include "daemon_process.hpp"

namespace {

using namespace grainflow_test;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

TEST(DaemonHttp, ServesTheSpecApiOverKeepAliveConnections) {
  Daemon d({});
  ASSERT_NE(d.port(), 0) << d.output();
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), d.port()));
  EXPECT_EQ(request(stream, http::verb::get, "/healthz").status, 200u);
  const Reply schema = request(stream, http::verb::get, "/api/v1/schema");
  EXPECT_EQ(schema.status, 200u);
  EXPECT_EQ(nlohmann::json::parse(schema.body)["title"], "grainflow job specification");
  const Reply dry =
      request(stream, http::verb::post, "/api/v1/jobs?dry_run=1", R"({"preset":"S2","resolution":"tiny"})");
  EXPECT_EQ(dry.status, 200u) << dry.body;
  const Reply bad =
      request(stream, http::verb::post, "/api/v1/jobs?dry_run=1", R"({"preset":"S2","set":{"x.y":1}})");
  EXPECT_EQ(bad.status, 400u);
  EXPECT_NE(bad.body.find("x.y: unknown field"), std::string::npos) << bad.body;
  EXPECT_EQ(request(stream, http::verb::get, "/../../etc/passwd").status, 400u);  // a dot segment
  EXPECT_EQ(d.stop(), 0) << d.output();
  EXPECT_NE(d.output().find("stopped"), std::string::npos);
}

TEST(DaemonHttp, HugeBodiesAre413AndTheDaemonKeepsServing) {
  Daemon d({"--body-limit", "4096"});
  ASSERT_NE(d.port(), 0) << d.output();
  const Reply big = request_once(d.port(), http::verb::post, "/api/v1/jobs", std::string(100000, ' '));
  EXPECT_EQ(big.status, 413u);
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/healthz").status, 200u);
}

TEST(DaemonHttp, MalformedHttpIs400) {
  Daemon d({});
  ASSERT_NE(d.port(), 0) << d.output();
  asio::io_context io;
  tcp::socket socket(io);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), d.port()));
  asio::write(socket, asio::buffer(std::string("NOT HTTP AT ALL\r\n\r\n")));
  std::string reply;
  beast::error_code ec;
  char buffer[1024];
  for (;;) {
    const std::size_t n = socket.read_some(asio::buffer(buffer), ec);
    if (ec) break;
    reply.append(buffer, n);
  }
  EXPECT_EQ(reply.rfind("HTTP/1.1 400", 0), 0u) << reply;
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/healthz").status, 200u);
}

TEST(DaemonHttp, SlowClientsAreCutOffAfterTheReadTimeout) {
  Daemon d({"--read-timeout", "1"});
  ASSERT_NE(d.port(), 0) << d.output();
  asio::io_context io;
  tcp::socket socket(io);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), d.port()));
  asio::write(socket, asio::buffer(std::string("GET /healthz HTTP/1.1\r\nHost: x\r\n")));  // never finished
  const auto start = std::chrono::steady_clock::now();
  char buffer[256];
  beast::error_code ec;
  while (!ec) socket.read_some(asio::buffer(buffer), ec);  // returns when the server closes
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(waited, 5.0) << "the server must close a stalled connection (read timeout 1 s)";
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/healthz").status, 200u);
}

TEST(DaemonHttp, TokenIsRequiredWhenConfigured) {
  const auto token_file =
      std::filesystem::temp_directory_path() / ("grainflowd-token-" + std::to_string(::getpid()));
  std::ofstream(token_file) << "0123456789abcdef0123\n";
  Daemon d({"--token-file", token_file.string()});
  ASSERT_NE(d.port(), 0) << d.output();
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/healthz").status, 200u);
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/api/v1/presets").status, 401u);
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/api/v1/presets", "", "wrong-token-000000").status,
            401u);
  EXPECT_EQ(request_once(d.port(), http::verb::get, "/api/v1/presets", "", "0123456789abcdef0123").status,
            200u);
  std::filesystem::remove(token_file);
}

TEST(DaemonHttp, RefusesNonLoopbackWithoutToken) {
  Daemon d({"--bind", "0.0.0.0"});
  EXPECT_EQ(d.port(), 0);
  EXPECT_EQ(d.wait(), 2);
  EXPECT_NE(d.output().find("without authentication"), std::string::npos) << d.output();
}

TEST(DaemonHttp, SigintStopsCleanly) {
  Daemon d({});
  ASSERT_NE(d.port(), 0) << d.output();
  EXPECT_EQ(d.stop(SIGINT), 0) << d.output();
}

}  // namespace
