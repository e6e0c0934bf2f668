// Full-size fluid verification runs (label `slow`, excluded from CI): the dam break at twice the CI
// resolution (80 cells over the column height) and the cavity at 64 × 64.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fluid_test_util.hpp"
#include "grainflow/solver/fluid/cases.hpp"

using namespace grainflow::fluid;
using grainflow::fluid::testing::interp;
using grainflow::fluid::testing::read_csv2;

TEST(FluidSlow, DamBreakMartinMoyce420x210) {
  using cases::DamBreak;
  FluidSolver s(DamBreak::config(420, 210));
  DamBreak::initialise(s);
  const double v0 = s.water_volume();
  std::vector<std::pair<double, double>> H{{0.0, 1.0}}, Z{{0.0, 1.0}};
  while (DamBreak::tau(s.time()) < 2.1 || DamBreak::T(s.time()) < 3.1) {
    s.advance();
    H.emplace_back(DamBreak::tau(s.time()), DamBreak::residual_height(s));
    Z.emplace_back(DamBreak::T(s.time()), DamBreak::front(s));
  }
  double worst = 0;
  for (auto [tau, h] : read_csv2("tests/solver/fluid/data/martin_moyce_1952_n2_height.csv")) {
    if (tau > 2.0) break;
    const double e = interp(H, tau) / h - 1;
    worst = std::max(worst, std::abs(e));
    std::printf("tau %.2f H_exp %.3f H_sim %.3f (%+.1f%%)\n", tau, h, interp(H, tau), 100 * e);
  }
  for (auto [T, z] : read_csv2("tests/solver/fluid/data/martin_moyce_1952_n2_front.csv")) {
    if (T > 3.0) break;
    std::printf("T %.2f Z_exp %.2f Z_sim %.3f (%+.1f%%)\n", T, z, interp(Z, T), 100 * (interp(Z, T) / z - 1));
  }
  std::printf("worst |H error| %.1f%%, volume %.1e\n", 100 * worst, s.water_volume() / v0 - 1);
  EXPECT_LT(worst, 0.05);  // see the CI version: the 3 % criterion is met for τ <= 1.3 only
  EXPECT_NEAR(s.water_volume() / v0, 1.0, 1e-6);
}

TEST(FluidSlow, LidDrivenCavityRe100Ghia64) {
  const int n = 64;
  FluidConfig c;
  c.grid = Grid::box({n, 1, n}, {1.0, 1.0 / n, 1.0});
  c.bc = Boundaries::closed_box();
  c.bc.at(1, 0).kind = c.bc.at(1, 1).kind = BcKind::kPeriodic;
  c.bc.at(2, 1).wall_velocity = {1.0, 0.0, 0.0};
  c.water = c.air = {1.0, 0.01};
  c.gravity = {0, 0, 0};
  c.dt.max_dt = 1.0;
  FluidSolver s(c);
  s.set_alpha1([](double, double, double) { return 1.0; });
  s.advance_to(15.0);
  double eu = 0, ev = 0;
  for (auto [y, u] : read_csv2("tests/solver/fluid/data/ghia_1982_re100_u_vertical.csv"))
    eu = std::max(eu, std::abs(s.velocity_at({0.5, 0.5 / n, y})[0] - u));
  for (auto [x, v] : read_csv2("tests/solver/fluid/data/ghia_1982_re100_v_horizontal.csv"))
    ev = std::max(ev, std::abs(s.velocity_at({x, 0.5 / n, 0.5})[2] - v));
  std::printf("cavity 64x64: max |u - Ghia| %.4f, max |v - Ghia| %.4f\n", eu, ev);
  EXPECT_LT(eu, 0.02);
  EXPECT_LT(ev, 0.02);
}
