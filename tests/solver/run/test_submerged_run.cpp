// A submerged collapse (S1, tiny) through the job runner, CFD-DEM end to end, against the dry D1 of the same
// column: the water slows the collapse (paper §4.3: the runout time scale is about twice the dry one).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {
namespace {

api::JobSpec tiny(const char* preset, double end_T) {
  api::SpecRequest request{
      preset, "tiny", nullptr, {"numerics.end_T=" + std::to_string(end_T), "numerics.threads=1"}, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  return spec;
}

RunSummary run_to(const api::JobSpec& spec, const std::filesystem::path& out) {
  RunOptions o;
  o.output = out;
  o.packing_cache_dir = GRAINFLOW_TEST_CACHE;  // D1 and S1 share the column, hence the packing
  return run_job(spec, o);
}

TEST(SubmergedRun, TinyS1IsSlowerThanDryD1AndWritesTheWater) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto s1_out = dir / ("s1-tiny-" + std::to_string(::getpid()) + ".h5");
  const auto d1_out = dir / ("d1-tiny-" + std::to_string(::getpid()) + ".h5");
  const api::JobSpec s1 = tiny("S1", 2.5), d1 = tiny("D1", 2.5);
  const RunSummary wet = run_to(s1, s1_out);
  const RunSummary dry = run_to(d1, d1_out);
  EXPECT_EQ(wet.status, "succeeded");
  EXPECT_EQ(wet.grains, dry.grains);
  std::printf("T = 2.5: runout (L - L0)/L0 dry %.3f, submerged %.3f\n", dry.final_runout_over_l0,
              wet.final_runout_over_l0);
  // Paper §4.3 / Fig. 12: at the same T the submerged front lags the dry one. Checked at T = 2.5, once the
  // dry front is well under way (with the presets' rolling resistance it has moved only ~2 bins by T = 1.5:
  // measured dry 0.177, submerged 0.110 there; at T = 2.5 dry 0.410, submerged 0.184). The check is only the
  // ordering, with one profile bin (2 d / l0) of margin.
  EXPECT_LT(wet.final_runout_over_l0 + 2.0 * s1.grains.diameter / s1.column.l0, dry.final_runout_over_l0);

  io::ResultReader r(s1_out);
  const auto T = r.series("T"), eta_max = r.series("water_surface_max"),
             p = r.series("basal_excess_pore_pressure");
  ASSERT_EQ(eta_max.size(), T.size());
  ASSERT_EQ(p.size(), T.size());
  // Still water at t = 0: surface at fluid.depth (exact initial alpha_1), no excess pore pressure.
  EXPECT_NEAR(eta_max.front(), s1.fluid.depth, 1e-9);
  EXPECT_NEAR(p.front(), 0.0, 1e-9);
  std::vector<std::size_t> dims;
  const auto eta = r.dataset("/profiles/eta", &dims);
  ASSERT_EQ(dims.size(), 2u);
  EXPECT_EQ(dims[0], T.size());
  const auto h = r.dataset("/profiles/h");
  EXPECT_EQ(h.size(), eta.size());
  const auto water = r.dataset("/snapshots/1/fields/alpha_water", &dims);
  ASSERT_EQ(dims.size(), 3u);
  EXPECT_GT(*std::max_element(water.begin(), water.end()), 0.99);
  EXPECT_LT(*std::min_element(water.begin(), water.end()), 0.01);
  EXPECT_FALSE(r.string_attribute("cost_split_s").empty());
  std::filesystem::remove(s1_out);
  std::filesystem::remove(d1_out);
}

}  // namespace
}  // namespace grainflow::run
