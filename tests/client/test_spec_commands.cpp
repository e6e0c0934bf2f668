// `grainflow schema|presets|params|spec|validate` as a user runs them: output, messages, exit codes.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../common/shell_process.hpp"

#include "grainflow/api/schema.hpp"

namespace {

using Result = grainflow_test::ProcessResult;  // out: stdout and stderr together

Result run(const std::string& args) {
  return grainflow_test::run_shell(std::string(GRAINFLOW_CLI) + " " + args + " 2>&1");
}

Result run_stdout(const std::string& args) {
  return run(args + " 2>/dev/null");
}

TEST(CliSpec, SchemaMatchesTheLibrary) {
  const Result r = run_stdout("schema");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out), grainflow::api::job_schema());
}

TEST(CliSpec, PresetsListsAllCases) {
  const Result r = run("presets");
  ASSERT_EQ(r.status, 0);
  for (const char* name : {"D1", "D2", "S1", "S2", "settling", "dam_break"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  const Result j = run_stdout("presets --json");
  ASSERT_EQ(j.status, 0);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(j.out)["S2"]["spec"]["fluid"]["depth"].get<double>(), 0.10);
}

TEST(CliSpec, SpecPrintsCanonicalJsonHashAndEstimate) {
  const Result r = run_stdout("spec --preset D1 --resolution tiny --set numerics.seed=5 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_EQ(j["spec"]["numerics"]["seed"], 5);
  EXPECT_EQ(j["spec_hash"].get<std::string>().size(), 64u);
  EXPECT_LE(j["estimate"]["grains"].get<int>(), 2000);
}

TEST(CliSpec, FieldErrorsArePrintedOnePerLineWithExitCode3) {
  const Result r =
      run("spec --preset S1 --set grains.diamter=1 --set column.phi0=0.9 --set fluid.depth=0.02");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("error: grains.diamter: unknown field (did you mean grains.diameter?)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("error: column.phi0: 0.9 is outside the allowed range [0.5, 0.64]"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("error: fluid.depth: 0.02 m is below column.h0 0.049 m"), std::string::npos) << r.out;
}

TEST(CliSpec, WarningsDoNotFailTheSpec) {
  const Result r = run("spec --preset settling");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("warning: numerics.cell_size"), std::string::npos) << r.out;
}

TEST(CliSpec, ValidateReadsAFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("grainflow-cli-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto good = dir / "good.json", bad = dir / "bad.json", broken = dir / "broken.json";
  std::ofstream(good) << R"({"column": {"l0": 0.05, "h0": 0.05}})";
  std::ofstream(bad) << R"({"column": {"l0": 0.05, "h0": 0.2}})";
  std::ofstream(broken) << R"({"column": )";
  EXPECT_EQ(run("validate " + good.string()).status, 0);
  const Result b = run("validate " + bad.string());
  EXPECT_EQ(b.status, 3);
  EXPECT_NE(b.out.find("column.h0"), std::string::npos) << b.out;
  const Result x = run("validate " + broken.string());
  EXPECT_EQ(x.status, 1);
  EXPECT_NE(x.out.find("not valid JSON"), std::string::npos) << x.out;
  EXPECT_EQ(run("validate " + (dir / "missing.json").string()).status, 1);
  std::filesystem::remove_all(dir);
}

TEST(CliSpec, HelpListsEveryParameterFromTheTable) {
  const Result r = run("spec --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("grains.rolling_friction"), std::string::npos);
  EXPECT_NE(r.out.find("numerics.cell_size"), std::string::npos);
  const Result p = run("params");
  EXPECT_NE(p.out.find("fluid.surface_tension"), std::string::npos);
}

TEST(CliSpec, BadCommandLinesExitWith2) {
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("frobnicate").status, 2);
  EXPECT_EQ(run("spec --no-such-flag").status, 2);
}

}  // namespace

namespace {

TEST(CliRun, TinyRunWritesAResultAndJsonProgress) {
  const auto out =
      std::filesystem::temp_directory_path() / ("grainflow-cli-run-" + std::to_string(::getpid()) + ".h5");
  const Result r = run_stdout(
      "run --preset D1 --resolution tiny --set numerics.end_T=0.5 --threads 2 --progress-json "
      "--packing-cache " GRAINFLOW_TEST_CACHE " --out " +
      out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream lines(r.out);
  std::string line, last;
  int progress = 0;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::json::parse(line);  // every stdout line is one JSON object
    if (j.contains("phase")) ++progress;
    last = line;
  }
  EXPECT_GE(progress, 2);
  const auto summary = nlohmann::json::parse(last)["summary"];
  EXPECT_EQ(summary["status"], "succeeded");
  EXPECT_NEAR(summary["final_T"].get<double>(), 0.5, 1e-3);
  EXPECT_TRUE(std::filesystem::exists(out));
  std::filesystem::remove(out);
  auto xmf = out;
  std::filesystem::remove(xmf.replace_extension(".xmf"));
}

TEST(CliRun, RefusesBadOverrides) {
  std::filesystem::remove("/tmp/never.h5");  // a leftover of an earlier run would pass for a written result
  const Result range =
      run("run --preset D1 --resolution tiny --set grains.rolling_friction=2 --out /tmp/never.h5");
  EXPECT_EQ(range.status, 3) << range.out;
  EXPECT_NE(range.out.find("grains.rolling_friction"), std::string::npos) << range.out;
  const Result bad = run("run --preset D1 --set grains.friction=-1 --out /tmp/never.h5");
  EXPECT_EQ(bad.status, 3);
  EXPECT_NE(bad.out.find("error: grains.friction"), std::string::npos) << bad.out;
  EXPECT_EQ(run("run --preset D1").status, 2) << "--out is required";
  EXPECT_FALSE(std::filesystem::exists("/tmp/never.h5"));
}

}  // namespace
