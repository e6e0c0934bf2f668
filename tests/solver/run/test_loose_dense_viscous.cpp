// Loose against dense submerged columns with the fluid's viscosity scaled to the grain size (tiny S1-loose,
// phi0 0.56, against S1-dense, 0.60, to T = 3, fluid.water_viscosity = 25 x 1e-3 Pa s). The tiny grains are
// 5 times the paper's, so at the water's viscosity their bed is 25 times as permeable (k ~ d^2) and pore
// pressures drain 25 times faster than in the experiment: the loose and dense columns then collapse alike
// (docs/validation.md "Loose and dense submerged columns"). Keeping d^2 / eta at the paper's value keeps the
// Darcy drainage time and the Stokes settling speed; the columns then show Rondon et al. (2011)'s signature:
// a positive basal excess pore pressure under the loose column as it starts, a negative one under the dense
// column while it dilates, and the loose column ahead. About 1 min with its two packings.
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "grainflow/api/presets.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {
namespace {

struct Measured {
  double pressure_start = 0.0;  // mean basal excess pore pressure under the column over 0 < T <= 1, Pa
  double pressure_next = 0.0;   // the same over 1 < T <= 2
  double runout_x99 = 0.0;      // (x99 - l0) / l0 at T = 3: the front of 99 % of the grain volume
};

// The mean of y over the series rows with t0 < T <= t1. A row lands on a whole DEM step, up to 1e-4 T past
// its nominal time, so the bounds take 0.01 T of slack (rows are 0.1 T apart), as
// bench/validation/loose_dense.py does.
double window_mean(const std::vector<double>& T, const std::vector<double>& y, double t0, double t1) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < T.size(); ++i)
    if (T[i] > t0 + 0.01 && T[i] <= t1 + 0.01) {
      sum += y[i];
      ++n;
    }
  EXPECT_GE(n, 10) << "rows in (" << t0 << ", " << t1 << "]";
  return n > 0 ? sum / n : 0.0;
}

Measured run_tiny(const char* preset) {
  api::SpecRequest request{preset,
                           "tiny",
                           nullptr,
                           {"numerics.end_T=3", "numerics.threads=1", "numerics.stop_at_rest=false",
                            "fluid.water_viscosity=0.025"},
                           nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  const auto out = std::filesystem::temp_directory_path() /
                   (std::string(preset) + "-viscous-" + std::to_string(::getpid()) + ".h5");
  RunOptions o;
  o.output = out;
  o.packing_cache_dir = GRAINFLOW_TEST_CACHE;
  EXPECT_EQ(run_job(spec, o).status, "succeeded");
  io::ResultReader r(out);
  const auto T = r.series("T"), p = r.series("basal_excess_pore_pressure"),
             x99 = r.series("runout_x99_over_l0");
  Measured m;
  m.pressure_start = window_mean(T, p, 0.0, 1.0);
  m.pressure_next = window_mean(T, p, 1.0, 2.0);
  m.runout_x99 = x99.back();
  EXPECT_NEAR(T.back(), 3.0, 1e-3);
  std::printf("%s: p' (0, 1] %+.1f Pa, (1, 2] %+.1f Pa, x99 runout at T = 3 %.3f\n", preset, m.pressure_start,
              m.pressure_next, m.runout_x99);
  std::filesystem::remove(out);
  return m;
}

TEST(LooseDenseViscousRun, LoosePorePressureRisesDenseFallsAndLooseRunsAhead) {
  const Measured loose = run_tiny("S1-loose"), dense = run_tiny("S1-dense");
  // Measured on packing seeds 1, 2, 3 (1 thread; seed 1 is the one run here), series rows 0.1 T apart. The
  // rows of the basal pressure scatter by 6-16 Pa, so a 10-row window mean carries 2-5 Pa (its standard
  // error, in brackets below); each bound lies at least two of those beyond every seed's value.
  // Loose column, 0 < T <= 1 (the gate lifts, the column contracts): +15.1 (3.2), +20.8 (5.1), +13.0 (2.0).
  EXPECT_GT(loose.pressure_start, 5.0);
  // Dense column, 1 < T <= 2 (it dilates as it starts to move): -16.0 (2.0), -22.8 (3.7), -10.1 (2.3).
  // Over 0 < T <= 1 it is near zero: +3.5, -0.2, -0.7.
  EXPECT_LT(dense.pressure_next, -4.0);
  // The loose column ahead at T = 3 (x99 runout): loose 0.108, 0.127, 0.118 against dense 0.087, 0.080,
  // 0.072; the smallest gap, 0.021, is twice the bound.
  EXPECT_GT(loose.runout_x99, dense.runout_x99 + 0.01);
}

}  // namespace
}  // namespace grainflow::run
