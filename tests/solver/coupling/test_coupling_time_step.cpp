// The CFD step of the coupling (CfdDemCoupling::choose_substeps, advance_to): whole DEM sub-steps, a growth
// limit that lets a step of one sub-step grow again, and landing on an output time without a sliver step.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "coupling_test_util.hpp"

namespace grainflow::coupling {
namespace {

using Tank = test::SinkingGrainsTank;

long substeps(const Tank& t, double dt) {
  return std::lround(dt / t.engine.config().dt);
}

// The fluid's growth limit dt <= 1.2 dt_old, rounded down to whole sub-steps, kept a step of one sub-step at
// one sub-step for ever (1.2 x 1 floors to 1): the S1 paper run fell into that at T = 0.32 and slowed 4x.
TEST(CouplingTimeStep, AStepOfOneSubStepGrowsAgain) {
  Tank t;
  const CouplingStepReport first = t.coupling.step();
  ASSERT_GT(first.substeps, 5);                                  // the stable CFD step here is many DEM steps
  EXPECT_EQ(t.coupling.step(t.engine.config().dt).substeps, 1);  // capped, as a landing step once was
  std::vector<int> grown;
  for (int s = 0; s < 8; ++s) grown.push_back(t.coupling.step().substeps);
  // n <= max(n_old + 1, floor(1.2 n_old)): 2, 3, 4, 5, 6, 7, 8, 9 (1.2 n_old adds less than one up to 9).
  for (std::size_t s = 0; s < grown.size(); ++s) EXPECT_EQ(grown[s], static_cast<int>(s) + 2) << s;
}

// advance_to lands on t_end in one step or two near-equal ones: never a step of a few sub-steps after a long
// one (its pressure scales as rho_f / dt and the grains would hold it for the whole next step).
TEST(CouplingTimeStep, LandsOnTheOutputTimeInNearEqualSteps) {
  Tank probe;
  const double dt_dem = probe.engine.config().dt;
  CouplingConfig fixed;
  fixed.coupling_interval = 10 * dt_dem;
  Tank t(fixed);
  std::vector<double> starts;
  const double t_end = t.coupling.time() + 21 * dt_dem;
  const int steps = t.coupling.advance_to(t_end, 0.0, [&] {
    starts.push_back(t.coupling.time());
    return true;
  });
  ASSERT_EQ(steps, 3);
  ASSERT_EQ(starts.size(), 3u);
  // 21 sub-steps at 10 per step: 10, then the last 11 as 6 + 5 (before: 10, 10, 1).
  EXPECT_EQ(substeps(t, starts[1] - starts[0]), 10);
  EXPECT_EQ(substeps(t, starts[2] - starts[1]), 6);
  EXPECT_EQ(substeps(t, t.coupling.time() - starts[2]), 5);
  EXPECT_NEAR(t.coupling.time(), t_end, 0.5 * dt_dem);
  EXPECT_NEAR(t.engine.time(), t_end, 0.5 * dt_dem);
  // The shortened landing steps leave the growth reference of the next step at the full step.
  EXPECT_EQ(substeps(t, t.water.last_dt()), 10);

  // max_dt caps every step; keep_going = false stops before the next step.
  Tank capped(fixed);
  int asked = 0;
  EXPECT_EQ(capped.coupling.advance_to(capped.coupling.time() + 100 * dt_dem, 4 * dt_dem,
                                       [&] { return ++asked <= 2; }),
            2);
  EXPECT_EQ(substeps(capped, capped.coupling.time()), 8);
}

}  // namespace
}  // namespace grainflow::coupling
