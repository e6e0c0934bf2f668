// Unit tests of the Slurm executor's pure parts: the command lines it builds (argv, never a shell line
// from request data), the batch script's quoting, and the parsing of sbatch/squeue/sacct output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "jobs/slurm_executor.hpp"

namespace {

using namespace grainflow::server;

TEST(SlurmExecutor, ShellQuoteSurvivesQuotesAndMetacharacters) {
  EXPECT_EQ(shell_quote("plain"), "'plain'");
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_EQ(shell_quote("$(rm -rf /); `x` \"y\""), "'$(rm -rf /); `x` \"y\"'");
}

TEST(SlurmExecutor, RunArgvPassesTheSpecFileResultAndThreads) {
  const auto argv = grainflow_run_argv("/opt/grainflow/bin/grainflow", "/data/jobs/j000001-0a1b2c3d",
                                       "/data/cache/packings", 4);
  ASSERT_GE(argv.size(), 9u);
  EXPECT_EQ(argv[0], "/opt/grainflow/bin/grainflow");
  EXPECT_EQ(argv[1], "run");
  auto value_of = [&](const std::string& flag) {
    const auto it = std::find(argv.begin(), argv.end(), flag);
    return it == argv.end() || it + 1 == argv.end() ? std::string("<missing>") : *(it + 1);
  };
  EXPECT_EQ(value_of("--spec"), "/data/jobs/j000001-0a1b2c3d/spec.json");
  EXPECT_EQ(value_of("--out"), "/data/jobs/j000001-0a1b2c3d/result.h5");
  EXPECT_EQ(value_of("--threads"), "4");
  EXPECT_EQ(value_of("--packing-cache"), "/data/cache/packings");
  EXPECT_NE(std::find(argv.begin(), argv.end(), "--progress-json"), argv.end());
  EXPECT_EQ(value_of("--checkpoint-dir"), "/data/jobs/j000001-0a1b2c3d/checkpoint");
  EXPECT_NE(std::find(argv.begin(), argv.end(), "--resume"), argv.end());
}

TEST(SlurmExecutor, BatchScriptExecsTheQuotedCommand) {
  const std::string script =
      batch_script("j000001-0a1b2c3d", {"/opt/g flow/grainflow", "run", "--out", "/d/it's"});
  EXPECT_EQ(script.rfind("#!/bin/sh\n", 0), 0u) << script;
  EXPECT_NE(script.find("\nexec '/opt/g flow/grainflow' 'run' '--out' '/d/it'\\''s'\n"), std::string::npos)
      << script;
}

// A job on ranks: one Slurm task per rank, started by srun through PMIx inside the allocation.
TEST(SlurmExecutor, AJobOnRanksAsksForOneTaskPerRankAndStartsThemWithSrun) {
  const auto argv = sbatch_argv(SlurmSettings{}, "j000007-00ff00ff", "/d", 2, 4);
  EXPECT_NE(std::find(argv.begin(), argv.end(), "--ntasks=4"), argv.end());
  EXPECT_NE(std::find(argv.begin(), argv.end(), "--cpus-per-task=2"), argv.end());
  const std::string script = batch_script("j000007-00ff00ff", {"/opt/grainflow", "run"}, 4, 2);
  EXPECT_NE(script.find("\nexec srun --mpi=pmix --ntasks=4 --cpus-per-task=2 '/opt/grainflow' 'run'\n"),
            std::string::npos)
      << script;
  EXPECT_EQ(batch_script("j000007-00ff00ff", {"/opt/grainflow", "run"}, 1).find("srun"), std::string::npos);
}

TEST(SlurmExecutor, SbatchArgvTakesOptionsFromTheSettingsOnly) {
  SlurmSettings s;
  s.partition = "compute";
  s.account = "granular";
  s.time_limit = "02:00:00";
  s.extra_args = {"--qos=normal", "--mem=4G"};
  const auto argv = sbatch_argv(s, "j000007-00ff00ff", "/data/jobs/j000007-00ff00ff", 3);
  const std::vector<std::string> expected = {"sbatch",
                                             "--parsable",
                                             "--job-name=grainflow-j000007-00ff00ff",
                                             "--chdir=/data/jobs/j000007-00ff00ff",
                                             "--output=/data/jobs/j000007-00ff00ff/slurm.out",
                                             "--error=/data/jobs/j000007-00ff00ff/slurm.err",
                                             "--ntasks=1",
                                             "--cpus-per-task=3",
                                             "--requeue",
                                             "--partition=compute",
                                             "--account=granular",
                                             "--time=02:00:00",
                                             "--qos=normal",
                                             "--mem=4G",
                                             "/data/jobs/j000007-00ff00ff/job.sbatch"};
  EXPECT_EQ(argv, expected);
  const auto bare = sbatch_argv(SlurmSettings{}, "j000007-00ff00ff", "/d", 1);
  for (const auto& a : bare) {
    EXPECT_EQ(a.find("--partition"), std::string::npos);
    EXPECT_EQ(a.find("--account"), std::string::npos);
    EXPECT_EQ(a.find("--time"), std::string::npos);
  }
}

TEST(SlurmExecutor, ParsesSbatchParsableOutput) {
  EXPECT_EQ(parse_sbatch_id("12345\n").value_or(""), "12345");
  EXPECT_EQ(parse_sbatch_id("77;cluster\n").value_or(""), "77");
  EXPECT_FALSE(parse_sbatch_id("").has_value());
  EXPECT_FALSE(parse_sbatch_id("sbatch: error: Batch job submission failed\n").has_value());
  EXPECT_FALSE(parse_sbatch_id("12a\n").has_value());
}

TEST(SlurmExecutor, ParsesSqueueAndSacctStateLines) {
  const auto states = parse_state_lines(
      "12|RUNNING\n13|PENDING\n14|CANCELLED by 0\n14.batch|CANCELLED\n"
      "15|completed|0:0\ngarbage\n|FAILED\n16|\n");
  ASSERT_EQ(states.size(), 4u);
  EXPECT_EQ(states.at("12"), "RUNNING");
  EXPECT_EQ(states.at("13"), "PENDING");
  EXPECT_EQ(states.at("14"), "CANCELLED");
  EXPECT_EQ(states.at("15"), "COMPLETED");
}

TEST(SlurmExecutor, ClassifiesSlurmStates) {
  for (const char* s : {"PENDING", "RUNNING", "COMPLETING", "CONFIGURING", "REQUEUED", "SUSPENDED"})
    EXPECT_EQ(classify_slurm_state(s), SlurmPhase::active) << s;
  EXPECT_EQ(classify_slurm_state("COMPLETED"), SlurmPhase::completed);
  EXPECT_EQ(classify_slurm_state("CANCELLED"), SlurmPhase::cancelled);
  for (const char* s : {"FAILED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL", "PREEMPTED"})
    EXPECT_EQ(classify_slurm_state(s), SlurmPhase::failed) << s;
}

TEST(SlurmExecutor, RunProcessCapturesOutputExitCodeAndTimesOut) {
  const auto ok = run_process({"sh", "-c", "echo out; echo err >&2; exit 3"}, 10);
  EXPECT_EQ(ok.exit_code, 3);
  EXPECT_EQ(ok.out, "out\n");
  EXPECT_EQ(ok.err, "err\n");
  // argv words are not re-split or expanded by a shell.
  const auto literal = run_process({"echo", "$(id)", "a;b"}, 10);
  EXPECT_EQ(literal.out, "$(id) a;b\n");
  const auto missing = run_process({"grainflow-no-such-command"}, 10);
  EXPECT_NE(missing.exit_code, 0);
  const auto slow = run_process({"sleep", "30"}, 0.3);
  EXPECT_EQ(slow.exit_code, -1);
  EXPECT_NE(slow.err.find("killed"), std::string::npos) << slow.err;
}

}  // namespace

namespace {

// Every flag the batch script passes is one `grainflow run --help` lists (the CLI is built with the daemon).
TEST(SlurmExecutor, RunArgvFlagsAreFlagsOfGrainflowRun) {
  std::string help;
  FILE* p = ::popen((std::string("'") + GRAINFLOW_CLI + "' run --help 2>&1").c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, p)) > 0) help.append(buffer, n);
  ::pclose(p);
  ASSERT_NE(help.find("--out"), std::string::npos) << help;
  int flags = 0;
  for (const auto& a : grainflow::server::grainflow_run_argv("grainflow", "/d/j", "/d/cache", 2)) {
    if (a.rfind("--", 0) != 0) continue;
    ++flags;
    EXPECT_NE(help.find("  " + a + " "), std::string::npos) << a << " is not in grainflow run --help:\n"
                                                            << help;
  }
  EXPECT_GE(flags, 5);
}

}  // namespace
