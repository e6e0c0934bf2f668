// Derived counts saturate instead of wrapping, and every one of them is checked against the limits.
#include <gtest/gtest.h>

#include <utility>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/validation.hpp"

namespace {

using namespace grainflow::api;

JobSpec preset(const char* name, const char* resolution = "paper") {
  JobSpec s;
  EXPECT_TRUE(make_preset(name, s));
  EXPECT_TRUE(apply_resolution(resolution, s).ok());
  return s;
}

bool has_error(const SpecReport& r, const std::string& field) {
  for (const auto& e : r.errors)
    if (e.field == field) return true;
  return false;
}

TEST(EstimateLimits, SaturatingCountNeverWraps) {
  EXPECT_EQ(saturating_count(0.0), 0);
  EXPECT_EQ(saturating_count(-5.0), 0);
  EXPECT_EQ(saturating_count(2.2), 3);
  EXPECT_EQ(saturating_count(1e300), static_cast<std::int64_t>(count_cap));
  EXPECT_EQ(saturating_count(std::numeric_limits<double>::infinity()), static_cast<std::int64_t>(count_cap));
  EXPECT_EQ(saturating_count(std::numeric_limits<double>::quiet_NaN()), static_cast<std::int64_t>(count_cap));
}

TEST(EstimateLimits, AFemtometreCellGivesAHugeGridNotANegativeOne) {
  JobSpec s = preset("dam_break");
  s.numerics.cell_size = 1e-15;
  const auto e = estimate(s);
  EXPECT_EQ(e.cell_count, static_cast<std::int64_t>(count_cap));
  EXPECT_GT(e.cfd_steps, 1'000'000'000'000LL);
  const auto r = validate(s);
  EXPECT_TRUE(has_error(r, "numerics.cell_size"));
}

TEST(EstimateLimits, TinyStepsAreRefusedByTheStepLimit) {
  JobSpec s = preset("D1", "tiny");
  s.numerics.dem_dt = 1e-300;
  EXPECT_EQ(estimate(s).dem_steps, static_cast<std::int64_t>(count_cap));
  EXPECT_TRUE(has_error(validate(s), "numerics.dem_dt"));
  JobSpec c = preset("S1", "tiny");
  c.numerics.coupling_interval = 1e-300;
  EXPECT_TRUE(has_error(validate(c), "numerics.coupling_interval"));
}

TEST(EstimateLimits, SnapshotsSeriesAndOutputBytesAreLimited) {
  JobSpec s = preset("D1", "tiny");
  s.output.snapshot_interval_T = 1e-6;
  EXPECT_TRUE(has_error(validate(s), "output.snapshot_interval_T"));
  JobSpec t = preset("D1", "tiny");
  t.output.series_interval_T = 1e-9;
  EXPECT_TRUE(has_error(validate(t), "output.series_interval_T"));
  JobSpec u = preset("D1", "tiny");
  ValidationLimits small;
  small.max_output_bytes = 1e5;  // a 100 kB result limit refuses even a tiny collapse's snapshots
  EXPECT_GT(estimate(u).output_bytes, 1e5);
  EXPECT_TRUE(has_error(validate(u, small), "output.snapshot_interval_T"));
}

// The defaults leave the paper's runs (Table 1 at paper resolution, to the presets' end) well inside.
TEST(EstimateLimits, ThePaperCasesPassTheDefaultLimits) {
  for (const char* name : {"D1", "D2", "S1", "S2", "dam_break", "settling"}) {
    const JobSpec s = preset(name);
    const auto r = validate(s);
    EXPECT_TRUE(r.ok()) << name << ": " << r.to_json().dump();
    const auto e = estimate(s);
    const ValidationLimits limits;
    EXPECT_LT(e.dem_steps * 10, limits.max_dem_steps) << name;
    EXPECT_LT(e.cfd_steps * 10, limits.max_cfd_steps) << name;
    EXPECT_LT(e.snapshots * 10, limits.max_snapshots) << name;
    EXPECT_LT(e.output_bytes * 10, limits.max_output_bytes) << name;
  }
}

}  // namespace

namespace {

// The projected time against the runs it comes from (docs/validation.md "Time to solution",
// docs/validation.md "Side walls", docs/scaling.md "The DEM on MPI ranks").
TEST(EstimateProjection, TheD1PaperRunOnTwoThreadsProjectsItsMeasuredTime) {
  JobSpec s = preset("D1");
  s.numerics.threads = 2;
  s.numerics.end_T = 9.3;  // the measured run stopped at rest at T = 9.30 after 1515 s of collapse
  const SpecEstimate e = estimate(s);
  EXPECT_EQ(e.projected_cores, 2);
  EXPECT_DOUBLE_EQ(e.particle_steps, static_cast<double>(e.grains) * static_cast<double>(e.dem_steps));
  // Its rate is that run's mean, so the projection is its time up to the step count's rounding (0.5 %).
  EXPECT_NEAR(e.projected_wall_s, 1515.0, 0.005 * 1515.0);
  // One thread: twice the time. numerics.threads 0 (all cores, unknown here) counts as one.
  s.numerics.threads = 1;
  const double one_thread = estimate(s).projected_wall_s;
  EXPECT_NEAR(one_thread, 2.0 * e.projected_wall_s, 1e-9 * one_thread);
  s.numerics.threads = 0;
  EXPECT_EQ(estimate(s).projected_wall_s, one_thread);
  EXPECT_EQ(estimate(s).projected_cores, 1);
}

TEST(EstimateProjection, RanksPayTheirGhostsAndMigrations) {
  JobSpec s = preset("D1");
  s.numerics.threads = 2;
  const double one_process = estimate(s).projected_wall_s;
  s.numerics.threads = 1;
  s.numerics.ranks = 2;
  const SpecEstimate two = estimate(s);
  EXPECT_EQ(two.projected_cores, 2);
  // Measured on the 2 cores, the 43k slab's DEM steps with the migration in place: 2 ranks x 1 thread take
  // 0.93-1.20 times one process on 2 threads (four alternating pairs, mean 1.05;
  // grainflow-bench-parallel-dem, docs/scaling.md); the model's ghosts and migrations give 1.04 here. Ranks
  // only add work in the model, so the ratio is above 1; the upper bound 1.3 is the measured spread with a
  // margin.
  EXPECT_GT(two.projected_wall_s / one_process, 1.0);
  EXPECT_LT(two.projected_wall_s / one_process, 1.3);
  // More ranks are faster, but less than in proportion (the ghosts of every cut and the migrations).
  s.numerics.ranks = 8;
  const double eight = estimate(s).projected_wall_s;
  EXPECT_LT(eight, two.projected_wall_s);
  EXPECT_GT(eight, two.projected_wall_s / 4.0);
  // A rank grid asked for (numerics.ranks_x x ranks_y) is the one whose ghosts are paid: the slab's 8 x 1
  // cuts across its 4 mm (7 cuts of 4 mm), 2 x 4 also along its 97.5 mm column (1 cut of 4 mm and 3 of
  // 97.5 mm): about 10 times the cut length, so more ghosts and a longer projection.
  s.numerics.ranks_x = 8;
  s.numerics.ranks_y = 1;
  EXPECT_EQ(estimate(s).projected_wall_s, eight);  // the grid the run would choose
  s.numerics.ranks_x = 2;
  s.numerics.ranks_y = 4;
  EXPECT_GT(estimate(s).projected_wall_s, 1.2 * eight);
}

// The ranks' imbalance against the step-weighted means measured through walled D1 collapses
// (grainflow-bench-parallel-balance, docs/scaling.md "The work imbalance"). The full-width tank at coarse
// resolution, 16, 64 and 256 boxes: 1.020, 1.046 and 1.108; tolerance 0.005, the fitted form's largest
// residual (0.001) with a margin. The 0.05 m tank at 1.6 mm grains, 8, 16 and 32 boxes: 1.0042, 1.0100 and
// 1.0253, which the form must not undercut (it errs high for finer packings).
// The step-weighted means of grainflow-bench-parallel-balance through the walled D1 collapse at coarse
// resolution (docs/scaling.md, "The work imbalance"): a dry run's boxes cut per slab, a run with water or air
// on the fluid's brick. The estimate lies above every measured value and within 0.005 of it (0.015 for the
// full width cut per slab, whose 256 boxes the form exceeds by 0.0127).
TEST(EstimateProjection, TheImbalanceOfTheRanksGrowsWithTheirBoxesAsMeasured) {
  JobSpec s = preset("D1", "coarse");
  s.tank.sides = tank_sides::walls;
  s.tank.width = 0.1;
  s.numerics.threads = 1;
  EXPECT_EQ(estimate(s).projected_imbalance, 1.0);  // one rank
  const std::pair<std::int64_t, double> per_slab[] = {{16, 1.0019}, {64, 1.0081}, {256, 1.0294}};
  for (const auto& [ranks, measured] : per_slab) {
    s.numerics.ranks = ranks;
    EXPECT_NEAR(estimate(s).projected_imbalance, measured, 0.015) << ranks;
    EXPECT_GE(estimate(s).projected_imbalance, measured) << ranks;
  }
  JobSpec narrow = preset("D1", "coarse");
  narrow.tank.sides = tank_sides::walls;
  narrow.tank.width = 0.05;
  JobSpec finer = narrow;
  finer.grains.diameter = 0.0016;
  const std::pair<std::int64_t, double> narrow_measured[] = {{8, 1.0017}, {16, 1.0035}, {32, 1.0072}};
  const std::pair<std::int64_t, double> finer_measured[] = {{8, 1.0009}, {16, 1.0020}, {32, 1.0033}};
  for (auto [spec, measured_values] :
       {std::pair{&narrow, &narrow_measured}, std::pair{&finer, &finer_measured}})
    for (const auto& [ranks, measured] : *measured_values) {
      spec->numerics.ranks = ranks;
      EXPECT_NEAR(estimate(*spec).projected_imbalance, measured, 0.005) << ranks;
      EXPECT_GE(estimate(*spec).projected_imbalance, measured) << ranks;
    }
  EXPECT_EQ(to_json(estimate(finer))["projected_imbalance"], estimate(finer).projected_imbalance);
  // With water, the grains share the fluid's brick of boxes.
  JobSpec wet = s;
  wet.fluid.depth = 0.08;
  const std::pair<std::int64_t, double> brick[] = {{16, 1.020}, {64, 1.046}, {256, 1.108}};
  for (const auto& [ranks, measured] : brick) {
    wet.numerics.ranks = ranks;
    EXPECT_NEAR(estimate(wet).projected_imbalance, measured, 0.005) << ranks;
  }
}

TEST(EstimateProjection, CoupledRunsAddTheCouplingAndScenariosWithoutAColumnHaveNone) {
  const double dry = estimate(preset("D1")).projected_wall_s;
  JobSpec s1 = preset("S1");
  s1.numerics.end_T = preset("D1").numerics.end_T;
  EXPECT_NEAR(estimate(s1).projected_wall_s / dry, 1.03, 1e-9);  // S1 paper: coupling 3 % of the DEM
  EXPECT_EQ(estimate(preset("dam_break")).projected_wall_s, 0.0);
  EXPECT_EQ(estimate(preset("settling")).projected_wall_s, 0.0);
  EXPECT_TRUE(to_json(estimate(preset("dam_break")))["projected_wall_s"].is_null());
}

}  // namespace
