// `grainflow run --checkpoint-dir DIR [--checkpoint-interval-s S] --resume` as an executor (the daemon, a
// Slurm script) uses it: SIGTERM mid-collapse checkpoints and exits 4, --resume continues from it, and the
// result's datasets equal an uninterrupted run's; --resume with an empty DIR starts fresh and says so.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../common/shell_process.hpp"

#include "grainflow/solver/io/result_file.hpp"

extern char** environ;

namespace {

using Result = grainflow_test::ProcessResult;  // out: stdout and stderr together

Result run(const std::string& args) {
  return grainflow_test::run_shell(std::string(GRAINFLOW_CLI) + " " + args + " 2>&1");
}

// Runs the CLI with `args`, sends SIGTERM once a --progress-json line reports the collapse at T >= stop_T.
Result run_until(std::vector<std::string> args, double stop_T) {
  args.insert(args.begin(), GRAINFLOW_CLI);
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, GRAINFLOW_CLI, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  Result r;
  std::string line;
  bool sent = false;
  char c;
  while (::read(fds[0], &c, 1) == 1) {
    r.out.push_back(c);
    if (c != '\n') {
      line.push_back(c);
      continue;
    }
    if (!sent && line.starts_with("{\"")) {
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_object() && j.value("phase", "") == "collapse" && j.value("T", 0.0) >= stop_T) {
        ::kill(pid, SIGTERM);
        sent = true;
      }
    }
    line.clear();
  }
  ::close(fds[0]);
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("grainflow-cli-ckpt-" + std::to_string(::getpid()) + name);
}

TEST(CliRunCheckpoints, SigtermThenResumeEqualsAnUninterruptedRun) {
  const std::string common =
      " --preset D1 --resolution tiny --set numerics.end_T=1.2 --threads 2 "
      "--packing-cache " GRAINFLOW_TEST_CACHE;
  const auto whole = temp_path("whole.h5"), resumed = temp_path("resumed.h5"), dir = temp_path("dir");
  std::filesystem::remove_all(dir);

  const Result usage = run("run" + common + " --out " + resumed.string() + " --resume");
  EXPECT_EQ(usage.status, 2) << usage.out;
  EXPECT_NE(usage.out.find("need --checkpoint-dir"), std::string::npos) << usage.out;
  const Result range =
      run("run" + common + " --out x.h5 --checkpoint-dir " + dir.string() + " --checkpoint-interval-s -3");
  EXPECT_EQ(range.status, 2) << range.out;

  const Result reference = run("run" + common + " --out " + whole.string());
  ASSERT_EQ(reference.status, 0) << reference.out;

  const Result stopped = run_until({"run",
                                    "--preset",
                                    "D1",
                                    "--resolution",
                                    "tiny",
                                    "--set",
                                    "numerics.end_T=1.2",
                                    "--threads",
                                    "2",
                                    "--packing-cache",
                                    GRAINFLOW_TEST_CACHE,
                                    "--out",
                                    resumed.string(),
                                    "--checkpoint-dir",
                                    dir.string(),
                                    "--checkpoint-interval-s",
                                    "1000",
                                    "--resume",
                                    "--progress-json",
                                    "--progress-interval-s",
                                    "0.02"},  // reports often enough to stop at T = 0.3 on a fast machine
                                   0.3);
  ASSERT_EQ(stopped.status, 4) << "SIGTERM: cancelled, partial result kept\n" << stopped.out;
  EXPECT_NE(stopped.out.find("starting from the beginning"), std::string::npos) << stopped.out;
  bool checkpoint = false;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".gfck") checkpoint = true;
  ASSERT_TRUE(checkpoint) << "SIGTERM writes a checkpoint";

  const Result done =
      run("run" + common + " --out " + resumed.string() + " --checkpoint-dir " + dir.string() + " --resume");
  ASSERT_EQ(done.status, 0) << done.out;
  EXPECT_NE(done.out.find("resuming from"), std::string::npos) << done.out;
  EXPECT_NE(done.out.find("resumed from T"), std::string::npos) << done.out;

  grainflow::io::ResultReader a(whole), b(resumed);
  ASSERT_FALSE(a.series_names().empty());
  for (const auto& name : a.series_names()) EXPECT_EQ(a.series(name), b.series(name)) << name;
  EXPECT_EQ(a.dataset("profiles/h"), b.dataset("profiles/h"));
  ASSERT_EQ(a.snapshot_count(), b.snapshot_count());
  for (std::size_t k = 0; k < a.snapshot_count(); ++k) {
    const std::string s = "snapshots/" + std::to_string(k) + "/";
    EXPECT_EQ(a.dataset(s + "particles/position"), b.dataset(s + "particles/position")) << k;
    EXPECT_EQ(a.dataset(s + "fields/solid_fraction"), b.dataset(s + "fields/solid_fraction")) << k;
  }
  for (auto p : {whole, resumed}) {
    std::filesystem::remove(p);
    std::filesystem::remove(p.replace_extension(".xmf"));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
