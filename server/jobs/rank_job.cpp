#include "jobs/rank_job.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <fstream>
#include <optional>
#include <thread>

extern char** environ;

namespace grainflow::server {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::string end_of_file(const fs::path& file, std::size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(std::max<std::streamoff>(0, in.tellg()));
  const std::size_t start = size > max_bytes ? size - max_bytes : 0;
  in.seekg(static_cast<std::streamoff>(start));
  std::string text(size - start, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

std::string default_grainflow() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& candidate :
         {self.parent_path() / "grainflow", self.parent_path().parent_path() / "client" / "grainflow"}) {
      if (fs::exists(candidate, ec)) return candidate.string();
    }
  }
  return "grainflow";
}

std::vector<std::string> mpirun_argv(const std::string& mpirun, int ranks,
                                     const std::vector<std::string>& grainflow_argv) {
  // --oversubscribe: more ranks than the node's slots still start (the daemon's --max-ranks is the limit);
  // Open MPI then also yields the cores of waiting ranks. As root, Open MPI needs its explicit consent.
  std::vector<std::string> argv = {mpirun, "-np", std::to_string(ranks), "--oversubscribe"};
  if (::geteuid() == 0) argv.push_back("--allow-run-as-root");
  argv.insert(argv.end(), grainflow_argv.begin(), grainflow_argv.end());
  return argv;
}

RankJobResult run_rank_job(const std::vector<std::string>& args, const fs::path& stderr_file,
                           const std::function<void(const json&)>& on_progress,
                           const std::function<bool()>& stop, double stop_grace_s, double kill_grace_s) {
  RankJobResult result;
  int out[2];
  if (::pipe2(out, O_CLOEXEC) != 0) {
    result.error = std::string("cannot make a pipe: ") + std::strerror(errno);
    return result;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_addopen(&actions, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // A process group of its own: the last resort (SIGKILL) reaches mpirun and the ranks it started.
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = posix_spawnp(&pid, argv[0], &actions, &attributes, argv.data(), environ);
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out[1]);
  if (spawned != 0) {
    ::close(out[0]);
    result.error = "cannot run " + args.front() + ": " + std::strerror(spawned);
    return result;
  }
  // Stopping: SIGUSR1 (the run's cancel: stop checkpoint and partial result), SIGTERM to mpirun after
  // stop_grace_s, SIGKILL to the whole group kill_grace_s later (a run that hangs, or a rank that died).
  using Clock = std::chrono::steady_clock;
  std::optional<Clock::time_point> stop_sent;
  int escalation = 0;
  const auto ask_to_stop = [&] {
    if (stop_sent) return;
    ::kill(pid, SIGUSR1);
    stop_sent = Clock::now();
  };
  const auto escalate = [&] {
    if (!stop_sent) return;
    const double waited = std::chrono::duration<double>(Clock::now() - *stop_sent).count();
    if (escalation == 0 && waited > stop_grace_s) {
      ::kill(pid, SIGTERM);
      escalation = 1;
    } else if (escalation == 1 && waited > stop_grace_s + kill_grace_s) {
      ::kill(-pid, SIGKILL);
      escalation = 2;
    }
  };
  std::string pending;
  std::exception_ptr failure;  // of on_progress: the run is stopped, and the failure rethrown once it ended
  const auto take_line = [&](const std::string& line) {
    if (line.empty()) return;
    json j = json::parse(line, nullptr, false);
    if (!j.is_object()) return;  // not ours (a launcher's message): ignored
    if (j.contains("summary")) {
      result.summary = j["summary"];
    } else if (on_progress && !failure) {
      try {
        on_progress(j);
      } catch (...) {
        failure = std::current_exception();
        ask_to_stop();
      }
    }
  };
  for (;;) {
    try {
      if (stop && stop()) ask_to_stop();
    } catch (...) {
      if (!failure) failure = std::current_exception();
      ask_to_stop();
    }
    escalate();
    pollfd fd{out[0], POLLIN, 0};
    const int ready = ::poll(&fd, 1, 100);
    if (ready < 0 && errno != EINTR) {  // cannot follow the run any more: end it
      ask_to_stop();
      ::kill(-pid, SIGKILL);
      break;
    }
    if (ready <= 0) continue;
    char buffer[4096];
    const ssize_t n = ::read(out[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    pending.append(buffer, static_cast<std::size_t>(n));
    for (std::size_t end; (end = pending.find('\n')) != std::string::npos;) {
      take_line(pending.substr(0, end));
      pending.erase(0, end + 1);
    }
  }
  take_line(pending);
  ::close(out[0]);
  // The pipe closed: mpirun has ended, or closed its stdout; wait for it, escalating a stop as above.
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid || (done < 0 && errno != EINTR)) break;
    try {
      if (stop && stop()) ask_to_stop();
    } catch (...) {
      ask_to_stop();
    }
    escalate();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (failure) std::rethrow_exception(failure);
  result.exit_code =
      WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  if (!result.summary.is_object() || (result.exit_code != 0 && result.exit_code != 4)) {
    result.error = end_of_file(stderr_file, 4000);
    if (result.error.empty())
      result.error = args.front() + " ended with exit code " + std::to_string(result.exit_code);
  }
  return result;
}

}  // namespace grainflow::server
