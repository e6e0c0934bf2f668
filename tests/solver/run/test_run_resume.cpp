// Verification: a tiny dry D1 collapse stopped at about half its time and resumed from its checkpoint writes
// datasets bitwise equal to an uninterrupted run (every /series dataset, the profiles, every snapshot's
// grains and solid-fraction field), with 1 and 2 threads, from a stop checkpoint (cancel / SIGTERM) and from
// a periodic one; a checkpoint of another thread count or spec is refused. The same for a tiny submerged S1
// (CFD-DEM: the fluid and coupling sections), whose datasets include the water surface and the fluid fields.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include <gtest/gtest.h>

#include "checkpoint.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {
namespace {

constexpr double end_T = 0.6;

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("grainflow-resume-" + std::to_string(::getpid()) + "-" + name);
}

api::JobSpec tiny_d1() {
  api::SpecRequest request{"D1", "tiny", nullptr, {"numerics.end_T=" + std::to_string(end_T)}, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  spec.output.snapshot_interval_T = 0.2;  // snapshots at T = 0, 0.2, 0.4, 0.6: two on each side of the stop
  return spec;
}

// A result file and its XDMF sidecar.
void remove_result(std::filesystem::path path) {
  std::filesystem::remove(path);
  std::filesystem::remove(path.replace_extension(".xmf"));
}

RunOptions options_for(const std::filesystem::path& out, int threads) {
  RunOptions o;
  o.output = out;
  o.threads = threads;
  o.packing_cache_dir = GRAINFLOW_TEST_CACHE;
  return o;
}

// Every dataset of the result file by path (`submerged`: also the water surface and the fluid fields).
std::map<std::string, std::vector<double>> datasets(const std::filesystem::path& path, bool submerged) {
  io::ResultReader r(path);
  std::map<std::string, std::vector<double>> all;
  for (const auto& name : r.series_names()) all["series/" + name] = r.series(name);
  for (const char* p : {"profiles/x", "profiles/T", "profiles/h"}) all[p] = r.dataset(p);
  if (submerged) all["profiles/eta"] = r.dataset("profiles/eta");
  for (std::size_t k = 0; k < r.snapshot_count(); ++k) {
    const std::string s = "snapshots/" + std::to_string(k) + "/";
    for (const char* p : {"particles/id", "particles/position", "particles/velocity", "particles/radius",
                          "particles/strip", "fields/solid_fraction", "fields/solid_fraction_over_phi0"})
      all[s + p] = r.dataset(s + p);
    if (submerged)
      for (const char* p : {"fields/alpha_water", "fields/velocity", "fields/pressure_dynamic"})
        all[s + p] = r.dataset(s + p);
  }
  return all;
}

void expect_same_datasets(const std::filesystem::path& a, const std::filesystem::path& b,
                          bool submerged = false) {
  const auto da = datasets(a, submerged), db = datasets(b, submerged);
  ASSERT_EQ(da.size(), db.size());
  for (const auto& [name, values] : da) {
    ASSERT_TRUE(db.count(name)) << name;
    // operator== on doubles: bitwise for finite values (the series hold no NaN).
    EXPECT_EQ(values, db.at(name)) << name << " differs after the resume";
  }
  EXPECT_GE(io::ResultReader(a).snapshot_count(), 4u);
}

// Stops the run (as SIGTERM would) once the collapse passes T = stop_T; returns the summary.
RunSummary run_and_stop(const api::JobSpec& spec, RunOptions options, double stop_T) {
  std::atomic<bool> cancel{false};
  options.cancel = &cancel;
  options.progress_interval_s = 0.0;
  options.on_progress = [&](const Progress& p) {
    if (p.phase == "collapse" && p.T >= stop_T) cancel = true;
  };
  return run_job(spec, options);
}

class ResumeThreads : public ::testing::TestWithParam<int> {};

TEST_P(ResumeThreads, StoppedAtHalfTimeAndResumedEqualsAnUninterruptedRun) {
  const int threads = GetParam();
  const auto spec = tiny_d1();
  const std::string tag = std::to_string(threads);
  const auto whole = temp_path("whole-" + tag + ".h5"), resumed = temp_path("resumed-" + tag + ".h5");
  const auto dir = temp_path("ckpt-" + tag);
  std::filesystem::remove_all(dir);
  const RunSummary reference = run_job(spec, options_for(whole, threads));
  ASSERT_EQ(reference.status, "succeeded");

  // 1. Stop checkpoint: the run is cancelled at T ~ 0.3 and checkpoints on its way out.
  auto options = options_for(resumed, threads);
  options.checkpoint_dir = dir;
  options.checkpoint_interval_s = 1e6;  // no periodic checkpoint: only the one of the stop
  const RunSummary stopped = run_and_stop(spec, options, 0.5 * end_T);
  ASSERT_EQ(stopped.status, "cancelled");
  EXPECT_EQ(stopped.checkpoints_written, 1u);
  EXPECT_LT(stopped.final_T, 0.75 * end_T);
  options.resume = true;
  std::vector<std::string> notices;
  options.on_notice = [&](const std::string& m) { notices.push_back(m); };
  const RunSummary done = run_job(spec, options);
  ASSERT_EQ(done.status, "succeeded");
  EXPECT_EQ(done.resumed_from_T, stopped.final_T);
  ASSERT_FALSE(notices.empty());
  EXPECT_NE(notices.back().find("resuming from"), std::string::npos) << notices.back();
  EXPECT_FALSE(std::filesystem::exists(dir)) << "a successful run removes its checkpoints";
  expect_same_datasets(whole, resumed);
  EXPECT_EQ(done.final_front_x, reference.final_front_x);
  EXPECT_EQ(done.T_at_rest, reference.T_at_rest);

  // 2. Periodic checkpoint, as after a kill -9: checkpoints after every chunk, stopped later, and the
  // stop checkpoint thrown away so that the resume starts from the last periodic one (mid-iteration state).
  remove_result(resumed);
  options.resume = false;
  options.checkpoint_interval_s = 0.0;
  const RunSummary stopped2 = run_and_stop(spec, options, 0.5 * end_T);
  ASSERT_EQ(stopped2.status, "cancelled");
  EXPECT_GT(stopped2.checkpoints_written, 2u);
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".gfck") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 2u) << "the newest two are kept";
  std::filesystem::remove(files.back());
  options.resume = true;
  const RunSummary done2 = run_job(spec, options);
  ASSERT_EQ(done2.status, "succeeded");
  // The periodic checkpoint was taken right after the last engine chunk, before that time's series row and
  // snapshot, which the resumed run takes itself.
  EXPECT_EQ(done2.resumed_from_T, stopped2.final_T);
  expect_same_datasets(whole, resumed);

  remove_result(whole);
  remove_result(resumed);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Threads, ResumeThreads, ::testing::Values(1, 2));

// A tiny submerged S1 (CFD-DEM) to T = 0.3, snapshots every 0.1: stopped at T ~ 0.15 and resumed.
api::JobSpec tiny_s1() {
  api::SpecRequest request{"S1", "tiny", nullptr, {"numerics.end_T=0.3"}, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  spec.output.snapshot_interval_T = 0.1;
  return spec;
}

class ResumeSubmerged : public ::testing::TestWithParam<int> {};

TEST_P(ResumeSubmerged, StoppedMidCollapseAndResumedEqualsAnUninterruptedRun) {
  const int threads = GetParam();
  const auto spec = tiny_s1();
  ASSERT_GT(spec.fluid.depth, 0.0);
  const std::string tag = "s1-" + std::to_string(threads);
  const auto whole = temp_path("whole-" + tag + ".h5"), resumed = temp_path("resumed-" + tag + ".h5");
  const auto dir = temp_path("ckpt-" + tag);
  std::filesystem::remove_all(dir);
  const RunSummary reference = run_job(spec, options_for(whole, threads));
  ASSERT_EQ(reference.status, "succeeded");

  // 1. Stop checkpoint (cancel / SIGTERM) at T ~ 0.15.
  auto options = options_for(resumed, threads);
  options.checkpoint_dir = dir;
  options.checkpoint_interval_s = 1e6;
  std::vector<std::string> notices;
  options.on_notice = [&](const std::string& m) { notices.push_back(m); };
  const RunSummary stopped = run_and_stop(spec, options, 0.15);
  ASSERT_EQ(stopped.status, "cancelled");
  EXPECT_EQ(stopped.checkpoints_written, 1u);
  EXPECT_GT(stopped.final_T, 0.1);  // mid-collapse: the gate is rising and the grains move
  EXPECT_LT(stopped.final_T, 0.25);
  for (const auto& m : notices) EXPECT_EQ(m.find("not written by this build"), std::string::npos) << m;
  options.resume = true;
  const RunSummary done = run_job(spec, options);
  ASSERT_EQ(done.status, "succeeded");
  EXPECT_EQ(done.resumed_from_T, stopped.final_T);
  ASSERT_FALSE(notices.empty());
  EXPECT_NE(notices.back().find("resuming from"), std::string::npos) << notices.back();
  EXPECT_FALSE(std::filesystem::exists(dir));
  expect_same_datasets(whole, resumed, true);
  EXPECT_EQ(done.final_front_x, reference.final_front_x);
  EXPECT_EQ(done.warnings, reference.warnings);

  // 2. Periodic checkpoint (mid-iteration state): the stop checkpoint thrown away.
  remove_result(resumed);
  options.resume = false;
  options.checkpoint_interval_s = 0.0;
  const RunSummary stopped2 = run_and_stop(spec, options, 0.15);
  ASSERT_EQ(stopped2.status, "cancelled");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".gfck") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 2u);
  std::filesystem::remove(files.back());
  options.resume = true;
  const RunSummary done2 = run_job(spec, options);
  ASSERT_EQ(done2.status, "succeeded");
  EXPECT_EQ(done2.resumed_from_T, stopped2.final_T);
  expect_same_datasets(whole, resumed, true);

  remove_result(whole);
  remove_result(resumed);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Threads, ResumeSubmerged, ::testing::Values(1, 2));

TEST(Resume, SubmergedCheckpointWithoutItsFluidSectionIsRefused) {
  const auto spec = tiny_s1();
  const auto out = temp_path("s1-nofluid.h5");
  const auto dir = temp_path("ckpt-s1-nofluid");
  std::filesystem::remove_all(dir);
  auto options = options_for(out, 1);
  options.checkpoint_dir = dir;
  options.checkpoint_interval_s = 1e6;
  ASSERT_EQ(run_and_stop(spec, options, 0.02).status, "cancelled");
  // Rewrite the checkpoint without its "fluid" section (as a build without the water state wrote it).
  std::filesystem::path file;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".gfck") file = e.path();
  ASSERT_FALSE(file.empty());
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  Checkpoint c = decode_checkpoint(bytes, file.string());
  ASSERT_NE(c.section("fluid"), nullptr);
  ASSERT_NE(c.section("coupling"), nullptr);
  std::erase_if(c.sections, [](const auto& s) { return s.first == "fluid"; });
  std::filesystem::remove(file);
  CheckpointStore(dir).write(c);
  options.resume = true;
  try {
    run_job(spec, options);
    FAIL() << "a submerged run must not resume without the fluid state";
  } catch (const CheckpointMismatch& e) {
    EXPECT_NE(std::string(e.what()).find("\"fluid\""), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
  remove_result(out);
}

TEST(Resume, RefusesACheckpointOfAnotherThreadCountOrSpecAndStartsFreshWithoutOne) {
  const auto spec = tiny_d1();
  const auto out = temp_path("refuse.h5");
  const auto dir = temp_path("ckpt-refuse");
  std::filesystem::remove_all(dir);
  auto options = options_for(out, 2);
  options.checkpoint_dir = dir;
  options.checkpoint_interval_s = 1e6;
  ASSERT_EQ(run_and_stop(spec, options, 0.1).status, "cancelled");

  auto other_threads = options;
  other_threads.threads = 1;
  other_threads.resume = true;
  try {
    run_job(spec, other_threads);
    FAIL() << "a checkpoint made with 2 threads must not resume with 1";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("threads 2 (this run: 1)"), std::string::npos) << e.what();
  }
  auto other_spec = spec;
  other_spec.grains.friction = 0.45;
  auto resume = options;
  resume.resume = true;
  try {
    run_job(other_spec, resume);
    FAIL() << "a checkpoint of another spec must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("spec hash"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);

  // --resume with an empty directory: a fresh start, said so.
  std::vector<std::string> notices;
  resume.on_notice = [&](const std::string& m) { notices.push_back(m); };
  std::atomic<bool> cancel{true};  // stop at once: only the decision matters here
  resume.cancel = &cancel;
  const RunSummary fresh = run_job(spec, resume);
  EXPECT_EQ(fresh.resumed_from_T, -1.0);
  ASSERT_FALSE(notices.empty());
  EXPECT_NE(notices.front().find("starting from the beginning"), std::string::npos) << notices.front();
  std::filesystem::remove_all(dir);
  remove_result(out);
}

}  // namespace
}  // namespace grainflow::run
