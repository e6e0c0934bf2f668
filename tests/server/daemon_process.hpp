#pragma once
// A grainflowd child process for integration tests, and a small HTTP client over real sockets.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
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
    std::vector<std::string> full = {binary(), "--port", "0", "--data-dir", data_dir_.string()};
    // GRAINFLOW_TEST_THREADS_PER_JOB replaces every --threads-per-job (the ThreadSanitizer preset runs jobs
    // on one OpenMP thread: Debian's libgomp is not instrumented, so its teams would show as races).
    if (const char* threads = std::getenv("GRAINFLOW_TEST_THREADS_PER_JOB"); threads && *threads)
      for (std::size_t i = 0; i + 1 < args.size(); ++i)
        if (args[i] == "--threads-per-job") args[i + 1] = threads;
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
    EXPECT_EQ(posix_spawn(&pid_, full[0].c_str(), &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    out_fd_ = out[0];
    // Read until the "listening on http://127.0.0.1:PORT" line, or the process ends.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      char c;
      const ssize_t n = ::read(out_fd_, &c, 1);
      if (n <= 0) break;
      append_output(&c, 1);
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

  // The daemon under test: this build's, or another build's from GRAINFLOW_TEST_GRAINFLOWD (to show that a
  // regression test fails on a build without the fix).
  static std::string binary() {
    const char* other = std::getenv("GRAINFLOW_TEST_GRAINFLOWD");
    return other && *other ? other : GRAINFLOWD;
  }
  unsigned short port() const { return port_; }
  pid_t pid() const { return pid_; }
  const std::string& output() const { return output_; }

  // Sends a signal and waits for the exit; returns the exit status and collects the remaining output.
  int stop(int signal = SIGTERM) {
    ::kill(pid_, signal);
    return wait();
  }

  // Waits for the exit while reading the output (a daemon blocked on a full pipe would never exit);
  // after `timeout_s` it is killed and -1 returned.
  int wait(int timeout_s = 60) {
    int status = 0;
    ::fcntl(out_fd_, F_SETFL, ::fcntl(out_fd_, F_GETFL) | O_NONBLOCK);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
    char buffer[4096];
    for (;;) {
      ssize_t n;
      while ((n = ::read(out_fd_, buffer, sizeof buffer)) > 0)
        append_output(buffer, static_cast<std::size_t>(n));
      if (::waitpid(pid_, &status, WNOHANG) == pid_) break;
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        exited_ = true;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    exited_ = true;
    ::fcntl(out_fd_, F_SETFL, ::fcntl(out_fd_, F_GETFL) & ~O_NONBLOCK);
    ssize_t n;
    while ((n = ::read(out_fd_, buffer, sizeof buffer)) > 0)
      append_output(buffer, static_cast<std::size_t>(n));
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  // Bytes the daemon wrote in all (output() keeps the first 4 MB of them).
  std::size_t output_bytes() const { return output_bytes_; }

 private:
  static inline int counter_ = 0;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool exited_ = false;
  unsigned short port_ = 0;
  void append_output(const char* data, std::size_t n) {
    output_bytes_ += n;
    constexpr std::size_t kept = 4 << 20;
    if (output_.size() < kept) output_.append(data, std::min(n, kept - output_.size()));
  }

  std::string output_;
  std::size_t output_bytes_ = 0;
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

// GET /api/v1/jobs/{id}.
inline nlohmann::json get_job(unsigned short port, const std::string& id) {
  return nlohmann::json::parse(request_once(port, http::verb::get, "/api/v1/jobs/" + id).body);
}

// Polls the job every poll_ms until its record satisfies `done`, or the timeout passes (a test failure).
inline nlohmann::json wait_for(unsigned short port, const std::string& id,
                               const std::function<bool(const nlohmann::json&)>& done, double timeout_s = 600,
                               int poll_ms = 200) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  nlohmann::json job;
  while (std::chrono::steady_clock::now() < deadline) {
    job = get_job(port, id);
    if (done(job)) return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(poll_ms));
  }
  ADD_FAILURE() << "timed out waiting for job " << id << ": " << job.dump();
  return job;
}

inline bool finished(const nlohmann::json& job) {
  const auto s = job["status"].get<std::string>();
  return s == "succeeded" || s == "failed" || s == "cancelled";
}

}  // namespace grainflow_test
