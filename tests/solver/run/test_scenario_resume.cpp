// Verification: the settling grain (CFD-DEM) and the dam break (fluid only) checkpoint and resume through the
// same run loop as the collapse: a run stopped at about half its time (the stop checkpoint of a cancel /
// SIGTERM, and a periodic one taken mid-iteration) and resumed writes datasets bitwise equal to an
// uninterrupted run (every /series dataset and every snapshot's grains and fields), with the same final
// state; a checkpoint without the sections a scenario continues from is refused, naming the section.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include <gtest/gtest.h>

#include "checkpoint.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("grainflow-scenario-resume-" + std::to_string(::getpid()) + "-" + name);
}

void remove_result(std::filesystem::path path) {
  std::filesystem::remove(path);
  std::filesystem::remove(path.replace_extension(".xmf"));
}

// A spec of `preset` to end_time, with four snapshot intervals (two on each side of a stop at half time).
api::JobSpec spec_of(const char* preset, const char* resolution, double end_time) {
  api::SpecRequest request{preset,
                           resolution,
                           nullptr,
                           {"numerics.end_time=" + std::to_string(end_time), "numerics.threads=1"},
                           nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  spec.output.snapshot_interval_T = 0.25 * end_time / api::estimate(spec).time_scale;
  return spec;
}

struct Case {
  const char* phase;
  api::JobSpec spec;
  std::vector<std::string> particle_datasets;  // of each snapshot (none for the dam break)
  std::vector<std::string> fields;
};

Case settling() {
  return {"settling",
          spec_of("settling", "paper", 0.2),
          {"id", "position", "velocity", "radius", "strip"},
          {"solid_fraction", "alpha_water", "velocity", "pressure_dynamic"}};
}

Case dam_break() {
  return {
      "dam_break", spec_of("dam_break", "tiny", 0.16), {}, {"alpha_water", "velocity", "pressure_dynamic"}};
}

std::map<std::string, std::vector<double>> datasets(const std::filesystem::path& path, const Case& s) {
  io::ResultReader r(path);
  std::map<std::string, std::vector<double>> all;
  for (const auto& name : r.series_names()) all["series/" + name] = r.series(name);
  for (std::size_t k = 0; k < r.snapshot_count(); ++k) {
    const std::string at = "snapshots/" + std::to_string(k) + "/";
    for (const auto& p : s.particle_datasets) all[at + "particles/" + p] = r.dataset(at + "particles/" + p);
    for (const auto& f : s.fields) all[at + "fields/" + f] = r.dataset(at + "fields/" + f);
  }
  return all;
}

void expect_same_datasets(const std::filesystem::path& a, const std::filesystem::path& b, const Case& s) {
  const auto da = datasets(a, s), db = datasets(b, s);
  ASSERT_EQ(da.size(), db.size());
  for (const auto& [name, values] : da) {
    ASSERT_TRUE(db.count(name)) << name;
    EXPECT_EQ(values, db.at(name)) << name << " differs after the resume";  // bitwise (no NaN)
  }
  EXPECT_GE(io::ResultReader(a).snapshot_count(), 4u);
  EXPECT_EQ(io::ResultReader(a).number_attribute("cfd_steps"),
            io::ResultReader(b).number_attribute("cfd_steps"));
}

// Stops the run (as SIGTERM would) once it passes t = stop_t.
RunSummary run_and_stop(const Case& s, RunOptions options, double stop_t) {
  std::atomic<bool> cancel{false};
  options.cancel = &cancel;
  options.progress_interval_s = 0.0;
  options.on_progress = [&](const Progress& p) {
    if (p.phase == s.phase && p.t >= stop_t) cancel = true;
  };
  return run_job(s.spec, options);
}

std::vector<std::filesystem::path> checkpoint_files(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".gfck") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

class ScenarioResume : public ::testing::TestWithParam<Case (*)()> {};

TEST_P(ScenarioResume, StoppedAtHalfTimeAndResumedEqualsAnUninterruptedRun) {
  const Case s = GetParam()();
  const double half = 0.5 * *s.spec.numerics.end_time;
  const auto whole = temp_path(std::string(s.phase) + "-whole.h5");
  const auto resumed = temp_path(std::string(s.phase) + "-resumed.h5");
  const auto dir = temp_path(std::string(s.phase) + "-ckpt");
  std::filesystem::remove_all(dir);
  RunOptions options;
  options.output = whole;
  options.threads = 1;
  const RunSummary reference = run_job(s.spec, options);
  ASSERT_EQ(reference.status, "succeeded");

  // 1. The stop checkpoint.
  options.output = resumed;
  options.checkpoint_dir = dir;
  options.checkpoint_interval_s = 1e6;  // no periodic checkpoint: only the one of the stop
  const RunSummary stopped = run_and_stop(s, options, half);
  ASSERT_EQ(stopped.status, "cancelled");
  EXPECT_EQ(stopped.checkpoints_written, 1u);
  EXPECT_LT(stopped.final_t, 0.75 * *s.spec.numerics.end_time);
  options.resume = true;
  std::vector<std::string> notices;
  options.on_notice = [&](const std::string& m) { notices.push_back(m); };
  const RunSummary done = run_job(s.spec, options);
  ASSERT_EQ(done.status, "succeeded");
  EXPECT_EQ(done.resumed_from_T, stopped.final_T);
  ASSERT_FALSE(notices.empty());
  EXPECT_NE(notices.back().find("resuming from"), std::string::npos) << notices.back();
  EXPECT_FALSE(std::filesystem::exists(dir)) << "a successful run removes its checkpoints";
  expect_same_datasets(whole, resumed, s);
  EXPECT_EQ(done.final_t, reference.final_t);
  EXPECT_EQ(done.final_front_x, reference.final_front_x);
  EXPECT_EQ(done.warnings, reference.warnings);
  EXPECT_EQ(io::ResultReader(resumed).number_attribute("resumed_from_T"), stopped.final_T);

  // 2. A periodic checkpoint (after every step), the stop checkpoint thrown away.
  remove_result(resumed);
  options.resume = false;
  options.checkpoint_interval_s = 0.0;
  ASSERT_EQ(run_and_stop(s, options, half).status, "cancelled");
  auto files = checkpoint_files(dir);
  ASSERT_EQ(files.size(), 2u) << "the newest two are kept";
  std::filesystem::remove(files.back());
  options.resume = true;
  const RunSummary done2 = run_job(s.spec, options);
  ASSERT_EQ(done2.status, "succeeded");
  expect_same_datasets(whole, resumed, s);
  EXPECT_EQ(done2.final_t, reference.final_t);

  remove_result(whole);
  remove_result(resumed);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ScenarioResume, ::testing::Values(&settling, &dam_break),
                         [](const auto& info) { return std::string(info.param().phase); });

// A settling checkpoint rewritten without its "coupling" section is refused, naming it.
TEST(ScenarioResumeRefusal, SettlingCheckpointWithoutItsCouplingSectionIsRefused) {
  const Case s = settling();
  const auto out = temp_path("settling-nocoupling.h5");
  const auto dir = temp_path("settling-nocoupling-ckpt");
  std::filesystem::remove_all(dir);
  RunOptions options;
  options.output = out;
  options.threads = 1;
  options.checkpoint_dir = dir;
  options.checkpoint_interval_s = 1e6;
  ASSERT_EQ(run_and_stop(s, options, 0.02).status, "cancelled");
  const auto files = checkpoint_files(dir);
  ASSERT_EQ(files.size(), 1u);
  std::string bytes;
  {
    std::ifstream in(files.front(), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  Checkpoint c = decode_checkpoint(bytes, files.front().string());
  for (const char* name : {"run", "dem", "fluid", "coupling"}) ASSERT_NE(c.section(name), nullptr) << name;
  std::erase_if(c.sections, [](const auto& section) { return section.first == "coupling"; });
  std::filesystem::remove(files.front());
  CheckpointStore(dir).write(c);
  options.resume = true;
  try {
    run_job(s.spec, options);
    FAIL() << "a settling run must not resume without the coupling state";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("\"coupling\""), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
  remove_result(out);
}

}  // namespace
}  // namespace grainflow::run
