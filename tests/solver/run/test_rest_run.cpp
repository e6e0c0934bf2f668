// The deposit fronts and the deposit rest criterion through the job runner on a tiny D1 (1739 grains, run
// to rest): T_stop is met and ends the run one window later, the early end only truncates the series (the
// rows before it are bitwise those of a run that goes on), and a run stopped inside the rest window and
// resumed from its checkpoint ends at the same T with the same T_stop and series.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("grainflow-rest-" + std::to_string(::getpid()) + "-" + name);
}

void remove_result(std::filesystem::path path) {
  std::filesystem::remove(path);
  std::filesystem::remove(path.replace_extension(".xmf"));
}

// Tiny D1 to T = 10 at most: it comes to rest by T ~ 6 (measured: T_stop 5.70, stopped at 6.80).
api::JobSpec tiny_d1(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> set = {"numerics.end_T=10"};
  set.insert(set.end(), extra.begin(), extra.end());
  api::SpecRequest request{"D1", "tiny", nullptr, set, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  spec.output.snapshot_interval_T = 2.0;
  return spec;
}

RunOptions options_for(const std::filesystem::path& out) {
  RunOptions o;
  o.output = out;
  o.threads = 1;  // one thread: two spin-waiting OpenMP threads are slow on a loaded two-core machine
  o.packing_cache_dir = GRAINFLOW_TEST_CACHE;
  return o;
}

double range(const std::vector<double>& v, std::size_t from) {
  const auto [lo, hi] = std::minmax_element(v.begin() + static_cast<std::ptrdiff_t>(from), v.end());
  return *hi - *lo;
}

// The run to rest, shared by the tests (made once).
class RestRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = new std::filesystem::path(temp_path("stop.h5"));
    summary_ = new RunSummary(run_job(tiny_d1(), options_for(*out_)));
  }
  static void TearDownTestSuite() {
    remove_result(*out_);
    delete out_;
    delete summary_;
  }
  static std::filesystem::path* out_;
  static RunSummary* summary_;
};
std::filesystem::path* RestRun::out_ = nullptr;
RunSummary* RestRun::summary_ = nullptr;

TEST_F(RestRun, TinyD1StopsOneWindowAfterTStopAndTheEarlyEndOnlyTruncates) {
  const auto spec = tiny_d1();
  const auto& out = *out_;
  const RunSummary& s = *summary_;
  ASSERT_EQ(s.status, "succeeded");
  std::printf("T_stop %.3f, final T %.3f, runout/l0: deposit %.4f, threshold %.4f, x99 %.4f, x999 %.4f\n",
              s.T_stop, s.final_T, s.final_runout_deposit_over_l0, s.final_runout_over_l0,
              s.final_runout_x99_over_l0, s.final_runout_x999_over_l0);
  // Dry motion stops by T ~ 3-6 (paper 4.1); the tiny column (h0/d ~ 12) within T = 10.
  ASSERT_GE(s.T_stop, 0.0) << "the deposit criterion was not met by T = 10";
  EXPECT_LT(s.T_stop, 9.0);
  EXPECT_NE(s.rest_criterion.find("deposit"), std::string::npos);
  // The run ends at the first sample a window of rest_window_T = 1 after T_stop (one series interval of
  // 0.05 T tolerance for the sample times, which fall on DEM steps).
  EXPECT_GE(s.final_T, s.T_stop + spec.numerics.rest_window_T - 1e-9);
  EXPECT_LE(s.final_T, s.T_stop + spec.numerics.rest_window_T + spec.output.series_interval_T + 1e-6);

  io::ResultReader r(out);
  EXPECT_NE(r.string_attribute("rest_criterion").find("rest_speed"), std::string::npos);
  const auto T = r.series("T"), front = r.series("front_deposit_x"), height = r.series("max_height");
  const auto speed = r.series("mean_speed");
  std::size_t stop = 0;
  while (stop < T.size() && T[stop] < s.T_stop - 1e-9) ++stop;
  ASSERT_LT(stop, T.size());
  // Over the window the criterion held: front within one bin, height within d, speed below the threshold.
  const double bin = spec.tank.length / std::floor(spec.tank.length / (2.0 * spec.grains.diameter));
  EXPECT_LE(range(front, stop), bin);
  EXPECT_LE(range(height, stop), spec.grains.diameter);
  const double threshold = spec.numerics.rest_speed * std::sqrt(9.81 * spec.grains.diameter);
  for (std::size_t i = stop; i < T.size(); ++i) EXPECT_LT(speed[i], threshold) << "T = " << T[i];
  // The summary's final values are the last row's.
  EXPECT_EQ(s.final_front_deposit_x, front.back());
  EXPECT_EQ(s.final_runout_x99_over_l0, r.series("runout_x99_over_l0").back());
  // The mass-based fronts are ordered (99 % of the volume lies behind 99.9 %).
  const auto x99 = r.series("front_x99"), x999 = r.series("front_x999");
  for (std::size_t i = 0; i < T.size(); ++i) EXPECT_LE(x99[i], x999[i]);

  // The kinetic-energy criterion (not met by these soft grains) lets the same run go on to T = 7.5: every
  // row the early end wrote is bitwise that run's, and T_stop is the same.
  const auto longer_out = temp_path("longer.h5");
  auto longer = tiny_d1({"numerics.rest_criterion=kinetic_energy", "numerics.end_T=7.5"});
  const RunSummary l = run_job(longer, options_for(longer_out));
  ASSERT_EQ(l.status, "succeeded");
  EXPECT_NEAR(l.final_T, 7.5, 1e-3);
  EXPECT_EQ(l.T_stop, s.T_stop);
  io::ResultReader rl(longer_out);
  for (const auto& name : r.series_names()) {
    const auto a = r.series(name), b = rl.series(name);
    ASSERT_LT(a.size(), b.size()) << name;
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << name << " differs before the early end";
  }
  remove_result(longer_out);
}

TEST_F(RestRun, StoppedInsideTheRestWindowAndResumedEndsTheSame) {
  const auto spec = tiny_d1();
  const auto& whole = *out_;
  const auto resumed = temp_path("resumed.h5"), dir = temp_path("ckpt");
  std::filesystem::remove_all(dir);
  const RunSummary& reference = *summary_;
  ASSERT_GE(reference.T_stop, 0.0);
  // Cancelled half way through the window (the checkpoint of the stop holds the rows; the criterion is
  // rebuilt from them), then resumed.
  auto options = options_for(resumed);
  options.checkpoint_dir = dir;
  options.checkpoint_interval_s = 1e6;
  std::atomic<bool> cancel{false};
  options.cancel = &cancel;
  options.progress_interval_s = 0.0;
  options.on_progress = [&](const Progress& p) {
    if (p.phase == "collapse" && p.T >= reference.T_stop + 0.5) cancel = true;
  };
  const RunSummary stopped = run_job(spec, options);
  ASSERT_EQ(stopped.status, "cancelled");
  EXPECT_LT(stopped.final_T, reference.final_T);
  options.cancel = nullptr;
  options.on_progress = nullptr;
  options.resume = true;
  const RunSummary done = run_job(spec, options);
  ASSERT_EQ(done.status, "succeeded");
  EXPECT_EQ(done.final_T, reference.final_T);
  EXPECT_EQ(done.T_stop, reference.T_stop);
  io::ResultReader a(whole), b(resumed);
  for (const auto& name : a.series_names()) EXPECT_EQ(a.series(name), b.series(name)) << name;
  remove_result(resumed);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace grainflow::run
