// The `settling` preset (paper §4.2) through the job runner: a CFD-DEM run end to end, its result file, its
// determinism. The physics against the ODE is verified in tests/solver/coupling/test_coupling_settling.cpp.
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

api::JobSpec settling_spec() {
  api::SpecRequest request{"settling", "paper", nullptr, {"numerics.threads=1"}, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  return spec;
}

std::filesystem::path temp_result(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string(name) + "-" + std::to_string(::getpid()) + ".h5");
}

TEST(SettlingRun, FallsThroughTheSurfaceToTerminalVelocity) {
  const api::JobSpec spec = settling_spec();
  RunOptions o;
  o.output = temp_result("settling");
  const RunSummary summary = run_job(spec, o);
  EXPECT_EQ(summary.status, "succeeded");
  EXPECT_EQ(summary.grains, 1);

  io::ResultReader r(o.output);
  EXPECT_EQ(r.string_attribute("spec_hash"), api::spec_hash(spec));
  const auto z = r.series("particle_z"), vz = r.series("particle_vz"), t = r.series("t");
  ASSERT_GT(z.size(), 20u);
  EXPECT_EQ(vz.size(), z.size());
  EXPECT_DOUBLE_EQ(z.front(), spec.fluid.depth + spec.settling.release_height);
  // It falls: reaches the water, and the fastest fall happens above or at the surface (the water slows it).
  EXPECT_LT(z.back(), 0.5 * spec.fluid.depth);
  const auto fastest = std::min_element(vz.begin(), vz.end()) - vz.begin();
  EXPECT_GT(z[static_cast<std::size_t>(fastest)], spec.fluid.depth - spec.numerics.cell_size);
  // In the middle of the water column it moves at the terminal velocity of the same drag law (10% at the
  // paper's 2.5 d cells, the coupling's acceptance criterion; the coupling tests measure the error: ~1%).
  const double vt = r.number_attribute("terminal_velocity_reference");
  std::size_t mid = 0;
  while (mid < z.size() && z[mid] > 0.5 * spec.fluid.depth) ++mid;
  ASSERT_LT(mid, z.size());
  EXPECT_NEAR(-vz[mid] / vt, 1.0, 0.10);
  EXPECT_GT(r.snapshot_count(), 1u);
  std::vector<std::size_t> dims;
  const auto water = r.dataset("/snapshots/0/fields/alpha_water", &dims);
  ASSERT_EQ(dims.size(), 3u);
  EXPECT_EQ(water.size(), dims[0] * dims[1] * dims[2]);
  EXPECT_DOUBLE_EQ(water.front(), 1.0);  // bottom cell: water
  EXPECT_DOUBLE_EQ(water.back(), 0.0);   // top cell: air

  // Deterministic: a second run gives the same trajectory bit for bit.
  RunOptions o2;
  o2.output = temp_result("settling-again");
  run_job(spec, o2);
  io::ResultReader r2(o2.output);
  EXPECT_EQ(r2.series("particle_z"), z);
  EXPECT_EQ(r2.series("particle_vz"), vz);
  std::filesystem::remove(o.output);
  std::filesystem::remove(o2.output);
}

}  // namespace
}  // namespace grainflow::run
