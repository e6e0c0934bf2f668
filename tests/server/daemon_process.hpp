#pragma once
// A grainflowd child process for integration tests, and a small HTTP client over real sockets.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

extern char** environ;

namespace grainflow_test {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

// A grainflowd child process; stdout is read until it prints its port.
class Daemon {
 public:
  // data_dir "" = a fresh temporary directory, removed afterwards; otherwise kept (restart tests).
  explicit Daemon(std::vector<std::string> args, std::filesystem::path data_dir = {}) {
    owns_data_dir_ = data_dir.empty();
    data_dir_ = owns_data_dir_
                    ? std::filesystem::temp_directory_path() /
                          ("grainflowd-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++))
                    : data_dir;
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
    if (owns_data_dir_) std::filesystem::remove_all(data_dir_);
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
  bool owns_data_dir_ = true;
};

struct Reply {
  unsigned status = 0;
  std::string body;
};

inline Reply request(beast::tcp_stream& stream, http::verb method, const std::string& target,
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

inline Reply request_once(unsigned short port, http::verb method, const std::string& target,
                          const std::string& body = "", const std::string& token = "") {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  return request(stream, method, target, body, token);
}

}  // namespace grainflow_test
