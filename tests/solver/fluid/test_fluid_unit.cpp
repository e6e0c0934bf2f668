// Unit tests of the fluid solver's building blocks: ghost filling, configuration checks, determinism,
// conservation of a short closed-box run, coupling accessors.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/cases.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"

using namespace grainflow::fluid;

TEST(FluidBoundary, WallGhostsGiveNoSlipAndMovingLid) {
  Grid g = Grid::box({4, 1, 4}, {1, 0.25, 1});
  Boundaries bc = Boundaries::closed_box();
  bc.at(2, 1).wall_velocity = {2.0, 0.0, 0.0};
  FaceVector u = make_face_vector(g);
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i <= 4; ++i) u.comp[0](i, 0, k) = 1.0 + i + 10 * k;
  fill_velocity_ghosts(u, bc);
  // No slip at the floor: the mean of ghost and first interior value is the wall velocity 0.
  EXPECT_DOUBLE_EQ(0.5 * (u.comp[0](2, 0, -1) + u.comp[0](2, 0, 0)), 0.0);
  // Moving lid: mean is the lid velocity.
  EXPECT_DOUBLE_EQ(0.5 * (u.comp[0](2, 0, 4) + u.comp[0](2, 0, 3)), 2.0);
  // Normal velocity on walls is zero and mirrored.
  EXPECT_DOUBLE_EQ(u.comp[0](0, 0, 1), 0.0);
  EXPECT_DOUBLE_EQ(u.comp[0](4, 0, 1), 0.0);
}

TEST(FluidBoundary, PeriodicWrapAndCollapsedDirection) {
  Grid g = Grid::box({5, 1, 3}, {1, 0.2, 1});
  g.collapsed = {false, true, false};
  Boundaries bc;
  for (int d = 0; d < 2; ++d) bc.at(d, 0).kind = bc.at(d, 1).kind = BcKind::kPeriodic;
  Array3 c = make_cell_field(g);
  for (int i = 0; i < 5; ++i) c(i, 0, 1) = i;
  fill_cell_ghosts(c, bc);
  EXPECT_DOUBLE_EQ(c(-1, 0, 1), 4.0);
  EXPECT_DOUBLE_EQ(c(-2, 0, 1), 3.0);
  EXPECT_DOUBLE_EQ(c(5, 0, 1), 0.0);
  EXPECT_DOUBLE_EQ(c(3, -2, 1), 3.0);  // collapsed y: every j reads the one stored plane
  EXPECT_EQ(c.stride(1), 0);
}

TEST(FluidConfig, RejectsBadParameters) {
  FluidConfig c = cases::DamBreak::config(10, 5);
  c.n_correctors = 0;
  EXPECT_THROW(FluidSolver{c}, std::invalid_argument);
  c = cases::DamBreak::config(10, 5);
  c.bc.at(0, 0).kind = BcKind::kPeriodic;  // only one side periodic
  EXPECT_THROW(FluidSolver{c}, std::invalid_argument);
  FluidSolver s(cases::DamBreak::config(10, 5));
  Array3 bad = make_cell_field(s.grid(), 0.0);  // α_f = 0 is not allowed
  EXPECT_THROW(s.set_void_fraction(bad), std::invalid_argument);
}

namespace {
std::vector<double> short_dam_break(int threads) {
  omp_set_num_threads(threads);
  FluidSolver s(cases::DamBreak::config(100, 50));  // 5000 cells: above the parallel threshold
  cases::DamBreak::initialise(s);
  for (int n = 0; n < 5; ++n) s.advance();
  std::vector<double> out = s.alpha1().raw();
  for (const auto& c : s.face_velocity().comp) out.insert(out.end(), c.raw().begin(), c.raw().end());
  out.push_back(s.time());
  return out;
}
}  // namespace

TEST(FluidDeterminism, BitwiseIdenticalForOneAndTwoThreads) {
  const int keep = omp_get_max_threads();
  const auto a = short_dam_break(1);
  const auto b = short_dam_break(2);
  const auto c = short_dam_break(2);
  omp_set_num_threads(keep);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b);  // fixed-order reductions: same bits for any thread count
  EXPECT_TRUE(b == c);
}

TEST(FluidSolverUnit, ShortClosedBoxRunConservesAndStaysBounded) {
  FluidConfig c;
  c.grid = Grid::box({24, 1, 24}, {0.1, 0.1 / 24, 0.1});
  c.bc = Boundaries::closed_box();
  c.bc.at(1, 0).kind = c.bc.at(1, 1).kind = BcKind::kPeriodic;
  FluidSolver s(c);
  s.set_alpha1_indicator([](double x, double, double z) { return x < 0.04 && z < 0.06; });
  s.set_hydrostatic_pressure();
  const double v0 = s.water_volume();
  double amin = 0, amax = 1, div = 0;
  for (int n = 0; n < 40; ++n) {
    const StepReport r = s.advance();
    amin = std::min(amin, r.vof.alpha_min);
    amax = std::max(amax, r.vof.alpha_max);
    div = std::max(div, r.max_divergence);
    for (const auto& p : r.pressure) EXPECT_LE(p.relative_residual, c.pressure_tol);
  }
  EXPECT_NEAR(s.water_volume() / v0, 1.0, 1e-9);
  EXPECT_GE(amin, -1e-6);
  EXPECT_LE(amax, 1 + 1e-6);
  EXPECT_GT(s.max_speed(), 0.05);  // it does collapse
}

TEST(FluidSolverUnit, CouplingAccessorsAtRest) {
  // Still water: ∇P = ρ g below the surface (what the grains' −V_p ∇P buoyancy needs), u = 0, α_1 = 1.
  FluidSolver s(cases::DamBreak::config(30, 15));
  s.set_alpha1([](double, double, double z) { return z < 0.1 ? 1.0 : 0.0; });
  s.set_hydrostatic_pressure();
  s.advance();
  const Vec3 x{0.3, 0.5 * s.grid().h[1], 0.05};
  const Vec3 gp = s.pressure_gradient_at(x);
  EXPECT_NEAR(gp[2], -998.2 * 9.81, 1e-6 * 998.2 * 9.81);
  EXPECT_NEAR(gp[0], 0.0, 1e-6);
  EXPECT_NEAR(s.alpha1_at(x), 1.0, 1e-12);
  EXPECT_NEAR(s.density_at(x), 998.2, 1e-9);
  EXPECT_LT(std::abs(s.velocity_at(x)[2]), 1e-6);
  // Implicit drag relaxes a moving fluid: with K = ρ/τ_K, u decays like exp(−t/τ_K) (no gravity, one phase).
  FluidConfig c;
  c.grid = Grid::box({8, 1, 8}, {1, 0.125, 1});
  for (int d = 0; d < 3; ++d) c.bc.at(d, 0).kind = c.bc.at(d, 1).kind = BcKind::kPeriodic;
  c.water = c.air = {1000.0, 0.0};
  c.gravity = {0, 0, 0};
  FluidSolver d(c);
  d.set_alpha1([](double, double, double) { return 1.0; });
  d.set_velocity([](double, double, double) { return Vec3{1.0, 0.0, 0.0}; });
  d.particle_implicit_coefficient().fill(1000.0 / 0.1);  // τ_K = 0.1 s
  for (int n = 0; n < 100; ++n) d.step(1e-3);
  // Backward Euler per step: (1 + Δt/τ)^−n.
  EXPECT_NEAR(d.cell_velocity(3, 0, 3)[0], std::pow(1.0 + 1e-3 / 0.1, -100), 1e-9);
  // Explicit source S accelerates it: dU/dt = S/ρ.
  d.particle_implicit_coefficient().fill(0.0);
  for (auto& f : d.particle_explicit_source()) f.fill(0.0);
  d.particle_explicit_source()[2].fill(500.0);  // +z, 0.5 m/s²
  const double w0 = d.cell_velocity(3, 0, 3)[2];
  for (int n = 0; n < 10; ++n) d.step(1e-3);
  EXPECT_NEAR(d.cell_velocity(3, 0, 3)[2] - w0, 0.5 * 1e-2, 1e-9);
}
