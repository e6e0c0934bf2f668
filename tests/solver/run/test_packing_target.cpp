// Packing to a requested solid fraction: tiny D1 columns packed to column.phi0 = 0.56 and 0.60 through the
// job runner land within 0.01 of their target, the reached value and its spread are in the result (summary
// JSON and the HDF5 file's summary attribute), and the packing cache tells the two targets apart.
// The CI build packs the tiny D1 column cut to half its length (l0 = 12 d, ~800 grains; 51 s of CPU for both
// targets); the `slow` build packs the whole tiny D1 column (~1650 grains, the calibration's; 96 s of CPU).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/dem/packing.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"
#include "packing_cache.hpp"
#include "packing_progress.hpp"

namespace grainflow::run {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("grainflow-target-" + std::to_string(::getpid()) + "-" + name);
}

#ifdef GRAINFLOW_PACKING_TARGET_SLOW
constexpr double kLengthFactor = 1.0;
#define PACKING_TARGET_SUITE PackingTargetSlow
#else
constexpr double kLengthFactor = 0.5;
#define PACKING_TARGET_SUITE PackingTarget
#endif

api::JobSpec tiny_d1(double phi0) {
  // end_T = 0.1: the packing is what is tested; the collapse only has to write a result.
  api::SpecRequest request{"D1",
                           "tiny",
                           nullptr,
                           {"column.phi0=" + std::to_string(phi0), "numerics.end_T=0.1",
                            "column.l0=" + std::to_string(0.0975 * kLengthFactor)},
                           nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  return spec;
}

TEST(PACKING_TARGET_SUITE, CacheKeyHoldsTheTarget) {
  EXPECT_NE(packing_key(tiny_d1(0.56)), packing_key(tiny_d1(0.60)));
  EXPECT_EQ(packing_key(tiny_d1(0.56)), packing_key(tiny_d1(0.56)));
}

TEST(PACKING_TARGET_SUITE, CalibratedFillFrictionKeepsTheDefaultFill) {
  // Every preset packs at 0.61 with 0.1 + 0.25 s (the pinned and golden runs): the map must give exactly
  // that.
  EXPECT_EQ(dem::fill_friction_for(0.61, 0.0).sliding, 0.1);
  EXPECT_EQ(dem::fill_friction_for(0.61, 0.0).rolling, 0.0);
  EXPECT_EQ(dem::fill_friction_for(0.61, 0.2).sliding, 0.1 + 0.25 * 0.2);
  // Looser targets need more friction during the fill.
  EXPECT_GT(dem::fill_friction_for(0.60, 0.0).sliding, dem::fill_friction_for(0.61, 0.0).sliding);
  EXPECT_GE(dem::fill_friction_for(0.56, 0.0).sliding, dem::fill_friction_for(0.60, 0.0).sliding);
}

TEST(PACKING_TARGET_SUITE, ProgressExtrapolatesTheDecayOfTheSettlingEnergy) {
  // KE / (N m g d) = 1e-2 exp(-k s) with k = 1e-4 per step reaches the threshold 1e-5 at s = ln(1e3) / k =
  // 69078 steps; the estimate from checks every 1000 steps must say so (exact for an exponential, up to the
  // rounding up to a whole step), and 1 s of wall per 1000 steps gives the ETA.
  PackingProgressEstimate e;
  dem::PackingProgress p;
  p.grains = 100;
  p.kinetic_tolerance = 1e-5;
  p.stage_min_steps = 2000;
  p.stage_max_steps = 400000;
  p.steps = p.stage_steps = 1000;
  p.kinetic_ratio = 1e-2;
  e.update(p, 1.0);
  EXPECT_EQ(e.eta_s(), 0.0) << "one check: no rate yet";
  EXPECT_TRUE(e.to_json()["steps_left"].is_null());
  EXPECT_TRUE(e.to_json()["fast_grains"].is_null()) << "the fill counts no fast grains";
  for (std::uint64_t s = 2000; s <= 5000; s += 1000) {
    p.steps = p.stage_steps = s;
    p.kinetic_ratio = 1e-2 * std::exp(-1e-4 * static_cast<double>(s - 1000));
    e.update(p, static_cast<double>(s) / 1000.0);
  }
  const double left = std::log(1e3) / 1e-4 - 4000.0;
  EXPECT_NEAR(e.to_json()["steps_left"].get<double>(), left, 1.0);
  EXPECT_NEAR(e.eta_s(), left / 1000.0, 2e-3);
  EXPECT_NEAR(e.fraction(), 5000.0 / (5000.0 + left), 1e-4);
  // A rising energy (the grains still falling): the ETA unknown again, the fraction held where it was (a
  // progress bar that jumps back to 0 % tells the user nothing).
  const double before = e.fraction();
  p.steps = p.stage_steps = 6000;
  p.kinetic_ratio = 1e3;
  e.update(p, 6.0);
  EXPECT_EQ(e.eta_s(), 0.0);
  EXPECT_TRUE(e.to_json()["steps_left"].is_null());
  EXPECT_EQ(e.fraction(), before);
  // Decaying again from that energy at the same rate: ln(1e8) / 1e-4 - 5000 = 179207 steps left after
  // s = 11000, a fraction of 0.058 below the 0.072 shown before the rise; the bar stays at 0.072.
  for (std::uint64_t s = 7000; s <= 11000; s += 1000) {
    p.steps = p.stage_steps = s;
    p.kinetic_ratio = 1e3 * std::exp(-1e-4 * static_cast<double>(s - 6000));
    e.update(p, static_cast<double>(s) / 1000.0);
  }
  const double left_again = std::log(1e8) / 1e-4 - 5000.0;
  EXPECT_NEAR(e.to_json()["steps_left"].get<double>(), left_again, 1.0);
  EXPECT_NEAR(e.eta_s(), left_again / 1000.0, 2e-3);
  EXPECT_EQ(e.fraction(), before);
}

// A restore whose energy is below its threshold but with too many grains fast (a ringing bed) ends in the
// quench and settles again from step 0 of a restore stage (dem::pack_column). The estimate counts the rest of
// the restore, the quench and one check of the settle after it; in the quench, its steps left and one check;
// in the settle after it, one check. Each with a finite ETA: a settle that starts again from its step 0 once
// gave 18446744073709532616 steps left (the last check's steps taken from the new count).
TEST(PACKING_TARGET_SUITE, ARingingRestoreCountsTheQuenchAndTheSettleAfterIt) {
  PackingProgressEstimate e;
  dem::PackingProgress p;
  p.grains = 1000000;
  p.kinetic_tolerance = 1e-5;
  p.check_steps = 1000;
  p.quench_steps = 6000;
  p.fast_grains_allowed = 10;
  p.stage = dem::PackingProgress::Stage::restore;
  p.stage_min_steps = 1000;
  p.stage_max_steps = 4000;  // min(quench_after, restore_steps)
  for (std::uint64_t s = 1000; s <= 3000; s += 1000) {
    p.steps = 72000 + s;
    p.stage_steps = s;
    p.kinetic_ratio = 4e-6;
    p.fast_grains = 40000;
    e.update(p, static_cast<double>(s) / 10.0);  // 10 steps per wall second from the run's start
  }
  EXPECT_EQ(e.to_json()["steps_left"], 1000 + 6000 + 1000) << "the restore's last check, the quench, a check";
  EXPECT_EQ(e.to_json()["stage"], "restore");
  p.stage = dem::PackingProgress::Stage::quench;
  p.stage_min_steps = p.stage_max_steps = 6000;
  p.steps = 77000;
  p.stage_steps = 1000;
  p.kinetic_ratio = 5e-8;
  p.fast_grains = 30;
  e.update(p, 500.0);
  EXPECT_EQ(e.to_json()["stage"], "quench");
  EXPECT_EQ(e.to_json()["fast_grains"], 30) << "the quench reports its fast grains";
  EXPECT_EQ(e.to_json()["steps_left"], 5000 + 1000);
  p.stage = dem::PackingProgress::Stage::restore;
  p.stage_min_steps = 1000;
  p.stage_max_steps = 20000;
  p.steps = 83000;
  p.stage_steps = 1000;  // settling again from its start
  p.kinetic_ratio = 1e-7;
  p.fast_grains = 3;
  e.update(p, 1100.0);
  const auto left = e.to_json()["steps_left"];
  EXPECT_EQ(e.to_json()["fast_grains_allowed"], 10);
  ASSERT_TRUE(left.is_number());
  EXPECT_LE(left.get<double>(), 1000.0);
  EXPECT_LE(e.eta_s(), 100.0 + 1e-9);  // 1000 steps at the run's 10 steps per wall second
  EXPECT_GT(e.fraction(), 0.98);
}

TEST(PACKING_TARGET_SUITE, TinyColumnsReachTheirTargetAndReportIt) {
  const auto cache = temp_path("cache");
  for (const double target : {0.56, 0.60}) {
    const api::JobSpec spec = tiny_d1(target);
    const auto out = temp_path("phi" + std::to_string(target) + ".h5");
    RunOptions options;
    options.output = out;
    options.threads = 2;
    options.packing_cache_dir = cache;  // shared by both targets: the second must not load the first
    options.progress_interval_s = 0.0;
    Progress last_fill;  // the last report of the packing's fill or restore
    options.on_progress = [&](const Progress& p) {
      if (p.phase == "packing" && p.packing.is_object()) last_fill = p;
    };
    const RunSummary summary = run_job(spec, options);
    ASSERT_EQ(summary.status, "succeeded");
    EXPECT_FALSE(summary.packing_from_cache) << "target " << target;
    // The packing's reports carry its rate so far: the placed grains times the steps done over the wall
    // time since the packing started, which is at most the whole packing's.
    ASSERT_TRUE(last_fill.packing.is_object());
    const double grain_steps = static_cast<double>(summary.grains) * last_fill.packing["steps"].get<double>();
    EXPECT_GT(last_fill.particle_steps_per_s, 0.0);
    EXPECT_GE(last_fill.particle_steps_per_s, grain_steps / summary.packing_wall_s);
    std::printf(
        "target %.2f: reached %.4f (spread %.4f, boxes %.4f-%.4f), fill friction %.3f rolling %.3f, "
        "%lld grains, packing %.1f s\n",
        target, summary.phi0_achieved, summary.phi0_spread, summary.phi0_min, summary.phi0_max,
        summary.fill_friction, summary.fill_rolling_friction, static_cast<long long>(summary.grains),
        summary.packing_wall_s);
    // The tolerance, 0.01 (the paper's own columns: 0.61 +- 0.005).
    EXPECT_NEAR(summary.phi0_achieved, target, 0.01) << "target " << target;
    EXPECT_GT(summary.phi0_spread, 0.0);
    EXPECT_LE(summary.phi0_min, summary.phi0_achieved);
    EXPECT_GE(summary.phi0_max, summary.phi0_achieved);
    EXPECT_DOUBLE_EQ(summary.fill_friction, dem::fill_friction_for(target, 0.0).sliding);
    EXPECT_DOUBLE_EQ(summary.fill_rolling_friction, dem::fill_friction_for(target, 0.0).rolling);
    // Within 0.01: no phi0 warning.
    for (const auto& w : summary.warnings) EXPECT_EQ(w.find("the packing reached"), std::string::npos) << w;

    io::ResultReader r(out);
    const auto stored = nlohmann::json::parse(r.string_attribute("summary"));
    EXPECT_DOUBLE_EQ(stored.at("phi0_achieved").get<double>(), summary.phi0_achieved);
    EXPECT_DOUBLE_EQ(stored.at("phi0_spread").get<double>(), summary.phi0_spread);
    std::filesystem::remove(out);
  }
  std::filesystem::remove_all(cache);
}

}  // namespace
}  // namespace grainflow::run
