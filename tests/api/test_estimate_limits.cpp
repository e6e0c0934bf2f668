// Derived counts saturate instead of wrapping, and every one of them is checked against the limits.
#include <gtest/gtest.h>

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
