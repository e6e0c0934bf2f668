// grainflowd as a real process on a free loopback port, spoken to over real sockets.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

extern char** environ;

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

// A grainflowd child process; stdout is read until it prints its port.
class Daemon {
 public:
  explicit Daemon(std::vector<std::string> args) {
    data_dir_ = std::filesystem::temp_directory_path() /
                ("grainflowd-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    std::vector<std::string> full = {GRAINFLOWD, "--port", "0", "--data-dir", data_dir_.string()};
    full.insert(full.end(), args.begin(), args.end());
    int out[2];
    EXPECT_EQ(::pipe(out), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_adddup2(&actions, out[1], 2);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    std::vector<char*> argv;
    for (auto& a : full) argv.push_back(a.data());
    argv.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid_, GRAINFLOWD, &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    out_fd_ = out[0];
    // Read until the "listening on http://127.0.0.1:PORT" line, or the process ends.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      char c;
      const ssize_t n = ::read(out_fd_, &c, 1);
      if (n <= 0) break;
      output_.push_back(c);
      if (c == '\n' && output_.find("listening on") != std::string::npos) {
        const auto colon = output_.rfind(':', output_.find(" (data dir"));
        port_ = static_cast<unsigned short>(std::stoi(output_.substr(colon + 1)));
        break;
      }
    }
  }

  ~Daemon() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
    std::filesystem::remove_all(data_dir_);
  }

  unsigned short port() const { return port_; }
  const std::string& output() const { return output_; }

  // Sends a signal and waits for the exit; returns the exit status and collects the remaining output.
  int stop(int signal = SIGTERM) {
    ::kill(pid_, signal);
    return wait();
  }

  int wait() {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    exited_ = true;
    char buffer[4096];
    ssize_t n;
    while ((n = ::read(out_fd_, buffer, sizeof buffer)) > 0)
      output_.append(buffer, static_cast<std::size_t>(n));
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  static inline int counter_ = 0;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool exited_ = false;
  unsigned short port_ = 0;
  std::string output_;
  std::filesystem::path data_dir_;
};

struct Reply {
  unsigned status = 0;
  std::string body;
};

Reply request(beast::tcp_stream& stream, http::verb method, const std::string& target,
              const std::string& body = "", const std::string& token = "") {
  http::request<http::string_body> req{method, target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
  req.prepare_payload();
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  return {res.result_int(), res.body()};
}

Reply request_once(unsigned short port, http::verb method, const std::string& target,
                   const std::string& body = "", const std::string& token = "") {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  return request(stream, method, target, body, token);
}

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
  EXPECT_EQ(request(stream, http::verb::get, "/../../etc/passwd").status, 404u);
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
