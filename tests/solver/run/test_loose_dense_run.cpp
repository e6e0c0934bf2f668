// Loose against dense submerged columns (tiny S1-loose, phi0 0.56, against S1-dense, 0.60, to T = 2): what
// the tiny resolution resolves of Rondon et al. (2011). The dense column dilates as it starts to move, more
// than the loose one, and more of the loose column is mobilised. The runout ratio and the sign of the dense
// column's pore pressure are not resolved at this resolution (docs/validation.md "Loose and dense submerged
// columns"), so they are not asserted here. `slow`: two CFD-DEM runs and two packings, about 2 min.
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
  double dilation = 0.0;   // phi_mean at T = 0 minus its mean over 1 < T <= 2
  double mobilised = 0.0;  // mean moving_fraction over 0 < T <= 2
};

Measured run_tiny(const char* preset) {
  api::SpecRequest request{preset, "tiny", nullptr, {"numerics.end_T=2", "numerics.threads=1"}, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  const auto out = std::filesystem::temp_directory_path() /
                   (std::string(preset) + "-" + std::to_string(::getpid()) + ".h5");
  RunOptions o;
  o.output = out;
  o.packing_cache_dir = GRAINFLOW_TEST_CACHE;
  EXPECT_EQ(run_job(spec, o).status, "succeeded");
  io::ResultReader r(out);
  const auto T = r.series("T"), phi = r.series("phi_mean"), moving = r.series("moving_fraction");
  Measured m;
  double phi_sum = 0.0, moving_sum = 0.0;
  int n_phi = 0, n_moving = 0;
  for (std::size_t i = 0; i < T.size(); ++i) {
    if (T[i] > 1.0 + 1e-9 && T[i] <= 2.0 + 1e-9) {
      phi_sum += phi[i];
      ++n_phi;
    }
    if (T[i] > 1e-9 && T[i] <= 2.0 + 1e-9) {
      moving_sum += moving[i];
      ++n_moving;
    }
  }
  EXPECT_GT(n_phi, 5);
  m.dilation = phi.front() - phi_sum / n_phi;
  m.mobilised = moving_sum / n_moving;
  std::printf("%s: phi_mean(0) %.4f, dilation by T = 2 %.4f, mobilised %.3f\n", preset, phi.front(),
              m.dilation, m.mobilised);
  std::filesystem::remove(out);
  return m;
}

TEST(LooseDenseRun, DenseDilatesMoreAndLooseMobilisesMore) {
  const Measured loose = run_tiny("S1-loose"), dense = run_tiny("S1-dense");
  // Measured (seed 1, 1 thread): dilation loose 0.0016 (phi_mean 0.5470 at T = 0), dense 0.0088 (0.5889 at
  // T = 0). The rows of phi_mean scatter by 0.0035 (loose) and 0.0054 (dense) over 1 < T <= 2, so each mean
  // of 10 rows carries ~0.001-0.0017 and their difference ~0.002: the margin 0.004 is two of those.
  EXPECT_GT(dense.dilation, loose.dilation + 0.004);
  // Measured: mobilised loose 0.50, dense 0.32 over 0 < T <= 2; the rows of moving_fraction scatter by 0.06
  // and 0.04 (standard errors of the 20-row means ~0.013 and 0.009): the margin 0.06 is one row's scatter,
  // over four standard errors of the difference.
  EXPECT_GT(loose.mobilised, dense.mobilised + 0.06);
}

}  // namespace
}  // namespace grainflow::run
