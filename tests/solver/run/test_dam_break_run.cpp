// The `dam_break` preset (Martin & Moyce 1952, no grains) through the job runner: the result file, the
// front and residual-height series against the experiment on the tiny grid, volume conservation. The
// accuracy criterion of the fluid solver itself (40 cells over the column height) is verified in
// tests/solver/fluid/test_fluid_verification.cpp (DamBreakMartinMoyce).
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "dam_break_case.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/fluid/cases.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {
namespace {

// (x, y) pairs of a two-column CSV; '#' comments and a header line are skipped.
std::vector<std::pair<double, double>> read_pairs(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<std::pair<double, double>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' ||
        !(std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '.'))
      continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    double x = 0.0, y = 0.0;
    if (fields >> x >> y) out.emplace_back(x, y);
  }
  return out;
}

// Linear interpolation of y(x) on increasing x.
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) {
  const auto it = std::lower_bound(x.begin(), x.end(), at);
  if (it == x.begin()) return y.front();
  if (it == x.end()) return y.back();
  const std::size_t i = static_cast<std::size_t>(it - x.begin());
  const double s = (at - x[i - 1]) / (x[i] - x[i - 1]);
  return y[i - 1] + s * (y[i] - y[i - 1]);
}

TEST(DamBreakRun, TinyGridFollowsMartinMoyceAndConservesWater) {
  api::SpecRequest request{
      "dam_break", "tiny", nullptr, {"numerics.end_time=0.16", "numerics.threads=1"}, nullptr};
  api::JobSpec spec;
  ASSERT_TRUE(api::build_spec(request, spec).ok());
  RunOptions o;
  o.output = std::filesystem::temp_directory_path() / ("dam-break-" + std::to_string(::getpid()) + ".h5");
  const RunSummary summary = run_job(spec, o);
  EXPECT_EQ(summary.status, "succeeded");
  EXPECT_EQ(summary.grains, 0);
  EXPECT_TRUE(summary.warnings.empty());

  io::ResultReader r(o.output);
  EXPECT_EQ(r.string_attribute("spec_hash"), api::spec_hash(spec));
  const auto t = r.series("t"), T_mm = r.series("T_mm"), tau = r.series("tau_mm");
  const auto Z = r.series("water_front_over_a"), H = r.series("residual_height_over_height");
  const auto volume = r.series("water_volume"), front = r.series("water_front_x");
  ASSERT_GT(t.size(), 20u);
  for (const auto& name : r.series_names()) EXPECT_EQ(r.series(name).size(), t.size()) << name;
  const double a = spec.dam_break.width;
  for (std::size_t i = 0; i < t.size(); ++i) {
    // Martin & Moyce's times: T = n t sqrt(g/a) with n^2 = 2, tau = t sqrt(g/a).
    EXPECT_NEAR(T_mm[i], t[i] * std::sqrt(2.0 * 9.81 / a), 1e-12 * (1.0 + T_mm[i]));
    EXPECT_NEAR(tau[i], t[i] * std::sqrt(9.81 / a), 1e-12 * (1.0 + tau[i]));
    EXPECT_DOUBLE_EQ(Z[i], front[i] / a);
    // The water volume is conserved (none reaches the open top).
    EXPECT_NEAR(volume[i] / volume.front(), 1.0, 1e-6);
    if (i > 0) {
      EXPECT_GE(front[i], front[i - 1] - 1e-12) << "the surge front went back at t = " << t[i];
    }
  }
  EXPECT_NEAR(H.front(), 1.0, 0.02);  // the column at rest: one cell's share of alpha_1 smearing at most
  EXPECT_GT(r.snapshot_count(), 1u);
  std::vector<std::size_t> dims;
  r.dataset("snapshots/1/fields/alpha_water", &dims);
  EXPECT_EQ(dims.size(), 3u);

  // Against the experiment (tests/solver/fluid/data, Martin & Moyce 1952 Table 2). On this
  // 10-cells-per-height grid the front (where the layer is one cell, 11 mm, thick) was measured within -2.6
  // ... +4.4 % of Z for 0.8 <= T <= 2.8, and H within 5.3 % for tau <= 2; the bounds below are regression
  // guards (10 % and 8 %), the 40-cell accuracy criterion (3 %) is the fluid verification test's.
  double worst_front = 0.0, worst_height = 0.0;
  for (const auto& [Tx, z] : read_pairs(std::string(GRAINFLOW_SOURCE_DIR) +
                                        "/tests/solver/fluid/data/martin_moyce_1952_n2_front.csv"))
    if (Tx >= 0.8 && Tx <= 2.8)
      worst_front = std::max(worst_front, std::abs(interpolate(T_mm, Z, Tx) / z - 1.0));
  for (const auto& [tx, h] : read_pairs(std::string(GRAINFLOW_SOURCE_DIR) +
                                        "/tests/solver/fluid/data/martin_moyce_1952_n2_height.csv"))
    if (tx <= 2.0) worst_height = std::max(worst_height, std::abs(interpolate(tau, H, tx) / h - 1.0));
  std::printf(
      "tiny dam break: worst front error %.1f %% (0.8 <= T <= 2.8), worst H error %.1f %% (tau <= 2)\n",
      100.0 * worst_front, 100.0 * worst_height);
  EXPECT_GT(worst_front, 0.0);  // the data were read
  EXPECT_LT(worst_front, 0.10);
  EXPECT_LT(worst_height, 0.08);
  std::filesystem::remove(o.output);
  std::filesystem::remove(std::filesystem::path(o.output).replace_extension(".xmf"));
}

TEST(DamBreakRun, WaterFrontIsWhereTheLayerIsOneCellThick) {
  // A block of water 0.1 m long and three cells deep in a 0.6 x 0.3 m tank of 0.01 m cells: the layer is
  // three cells thick up to the cell centre at 0.095 m and empty at 0.105 m, so the one-cell crossing lies
  // two thirds of the way: 0.095 + 0.01 * 2/3.
  fluid::FluidSolver s(fluid::cases::DamBreak::config(60, 30));
  s.set_alpha1_indicator([](double x, double, double z) { return x < 0.1 && z < 0.03; });
  EXPECT_NEAR(water_front_x(s), 0.095 + 0.01 * 2.0 / 3.0, 1e-9);
  EXPECT_NEAR(residual_column_height(s), 0.03, 1e-9);
}

}  // namespace
}  // namespace grainflow::run
