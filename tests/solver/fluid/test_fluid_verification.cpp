// Fluid solver verification: physics against analytic solutions and experiments (label `verification`).
// Each assertion states its tolerance and the source of the reference. CI-sized grids; see
// test_fluid_slow.cpp for the full-size versions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "fluid_test_util.hpp"
#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/cases.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"

using namespace grainflow::fluid;
using grainflow::fluid::testing::interp;
using grainflow::fluid::testing::read_csv2;

namespace {

FluidConfig tank(int nx, int nz, double lx, double lz) {
  FluidConfig c;
  c.grid = Grid::box({nx, 1, nz}, {lx, lx / nx, lz});
  c.bc = Boundaries::open_tank();
  return c;
}

}  // namespace

// Still water (σ = 0) in the open tank: the balanced-force MAC discretisation keeps it at rest.
TEST(FluidVerification, StillWaterTank) {
  const double depth = 0.1;
  FluidConfig c = tank(60, 30, 0.6, 0.3);  // h = 1 cm, interface on a face
  FluidSolver s(c);
  s.set_alpha1([&](double, double, double z) { return z < depth ? 1.0 : 0.0; });
  s.set_hydrostatic_pressure();
  const double v0 = s.water_volume();
  s.advance_to(1.0);
  const double umax = s.max_speed();
  const double g = 9.81, zc = 0.5 * c.grid.h[2];
  // P(z) = ρ_w g (d − z) + ρ_a g (H − d): water column plus the air above it (P = 0 at the open top).
  const double p_exact = c.water.rho * g * (depth - zc) + c.air.rho * g * (0.3 - depth);
  const double p_sim = s.cell_pressure(30, 0, 0);
  std::printf(
      "still water after %.3f s (%ld steps): max|u| = %.3e m/s; bottom P analytic %.4f Pa, simulated %.4f Pa "
      "(rel err %.2e); volume rel change %.2e\n",
      s.time(), s.steps(), umax, p_exact, p_sim, std::abs(p_sim / p_exact - 1), s.water_volume() / v0 - 1);
  EXPECT_LT(umax, 1e-5);                           // acceptance criterion: max|u| < 1e-5 m/s after 1 s
  EXPECT_NEAR(p_sim / p_exact, 1.0, 1e-3);         // acceptance criterion: ρgh within 0.1 %
  EXPECT_NEAR(s.water_volume() / v0, 1.0, 1e-10);  // closed for water: volume conserved
}

// A fluid at rest containing regions of uniform α_f < 1 (under water, in air and across the interface)
// stays at rest: −α_f ∇P_m balances −α_f (g·X) ∇ρ whatever α_f is.
TEST(FluidVerification, PorousRegionAtRestNoSpuriousFlow) {
  const double depth = 0.1;
  FluidConfig c = tank(60, 30, 0.6, 0.3);
  FluidSolver s(c);
  s.set_alpha1([&](double, double, double z) { return z < depth ? 1.0 : 0.0; });
  Array3 af = make_cell_field(s.grid(), 1.0);
  for (int k = 0; k < 30; ++k)
    for (int i = 0; i < 60; ++i) {
      const double x = s.grid().center(0, i), z = s.grid().center(2, k);
      if (x > 0.1 && x < 0.2 && z < 0.06) af(i, 0, k) = 0.4;                // under water
      if (x > 0.3 && x < 0.4 && z > 0.07 && z < 0.13) af(i, 0, k) = 0.45;   // across the interface
      if (x > 0.45 && x < 0.55 && z > 0.15 && z < 0.25) af(i, 0, k) = 0.6;  // in air
    }
  s.set_void_fraction_now(af);
  s.set_hydrostatic_pressure();
  const double v0 = s.water_volume();
  s.advance_to(0.5);
  std::printf("porous regions at rest after %.2f s: max|u| = %.3e m/s, volume rel change %.2e\n", s.time(),
              s.max_speed(), s.water_volume() / v0 - 1);
  EXPECT_LT(s.max_speed(), 1e-5);  // the still tank's acceptance criterion: rest to solver tolerance
  EXPECT_NEAR(s.water_volume() / v0, 1.0, 1e-10);
}

// α_f changing in time (a "grain cloud" moving through the free surface): α_1 stays bounded and the water
// volume Σ α_f α_1 V is conserved, because the VOF fluxes satisfy the volumetric continuity with ∂α_f/∂t.
TEST(FluidVerification, MovingVoidFractionKeepsAlphaBounded) {
  FluidConfig c = tank(40, 40, 0.2, 0.2);
  FluidSolver s(c);
  s.set_alpha1([](double, double, double z) { return z < 0.1 ? 1.0 : 0.0; });
  s.set_hydrostatic_pressure();
  auto cloud = [&](double t) {
    Array3 af = make_cell_field(s.grid(), 1.0);
    const double xc = 0.05 + 0.5 * t, zc = 0.1 + 0.02 * std::sin(20 * t), r = 0.025;
    for (int k = 0; k < 40; ++k)
      for (int i = 0; i < 40; ++i) {
        const double dx = s.grid().center(0, i) - xc, dz = s.grid().center(2, k) - zc;
        af(i, 0, k) = 1.0 - 0.45 * std::exp(-(dx * dx + dz * dz) / (r * r));
      }
    return af;
  };
  s.set_void_fraction_now(cloud(0.0));
  const double v0 = s.water_volume();
  double amin = 0, amax = 1;
  const double dt = 1e-3;
  for (int n = 0; n < 200; ++n) {
    s.set_void_fraction(cloud((n + 1) * dt));
    const StepReport r = s.step(dt);
    amin = std::min(amin, r.vof.alpha_min);
    amax = std::max(amax, r.vof.alpha_max);
  }
  const double dv = s.water_volume() / v0 - 1;
  std::printf(
      "moving alpha_f, 200 steps: alpha_1 in [%.3e, 1 + %.3e] before clipping, volume rel change %.2e, "
      "max|u| %.3f m/s\n",
      amin, amax - 1, dv, s.max_speed());
  EXPECT_GE(amin, -1e-6);  // acceptance criterion: 0 <= α_1 <= 1 within 1e-6
  EXPECT_LE(amax, 1.0 + 1e-6);
  EXPECT_LT(std::abs(dv), 1e-6);  // acceptance criterion: water volume conserved to 1e-6
}

// A "breathing" bed: α_f = 0.6 + ε sin ωt (ε = 1e-4, period 0.2 s) in a bed region (0.2 < x < 0.4,
// z < 0.04) under still water 0.1 m deep (surface on a face) and 0.105 m deep (mid-cell), air above, open
// top. Continuity ∂α_f/∂t + ∇·(α_f u) = 0 makes the bed absorb/expel the volume rate Q(t) = A_bed ε ω cos ωt
// (per unit slab depth), which, the open top being the only way out, lowers and lifts the water column and
// the air above it at the displacement speed U = A_bed ε ω / L_tank = 4.2e-5 m/s. Near the bed the local
// speed is up to A_bed ε ω / (bed width) = 1.3e-4 m/s (3 U); nothing should move faster than a few U, the
// light air (ρ_a/ρ_w = 1.2e-3) included.
TEST(FluidVerification, BreathingBedNoSpuriousAirFlow) {
  const double eps = 1e-4, omega = 2 * std::numbers::pi / 0.2;
  const double bx0 = 0.2, bx1 = 0.4, bz1 = 0.04;
  const double U = (bx1 - bx0) * bz1 * eps * omega / 0.6;  // analytic displacement speed amplitude
  for (const double depth : {0.1, 0.105}) {
    FluidConfig c = tank(60, 30, 0.6, 0.3);
    FluidSolver s(c);
    s.set_alpha1_indicator([&](double, double, double z) { return z < depth; }, 8);
    auto bed = [&](double t) {
      Array3 af = make_cell_field(s.grid(), 1.0);
      for (int k = 0; k < 30; ++k)
        for (int i = 0; i < 60; ++i) {
          const double x = s.grid().center(0, i), z = s.grid().center(2, k);
          if (x > bx0 && x < bx1 && z < bz1) af(i, 0, k) = 0.6 + eps * std::sin(omega * t);
        }
      return af;
    };
    s.set_void_fraction_now(bed(0.0));
    s.set_hydrostatic_pressure();
    const double v0 = s.water_volume();
    double ua = 0, uw = 0;  // max |u| at the cell centres over the run: air (α_1 < 1/2) and water
    while (s.time() < 0.6 - 1e-12) {
      const double dt = std::min(s.suggest_time_step().chosen, 0.6 - s.time());
      s.set_void_fraction(bed(s.time() + dt));
      s.step(dt);
      for (int k = 0; k < 30; ++k)
        for (int i = 0; i < 60; ++i) {
          const Vec3 v = s.cell_velocity(i, 0, k);
          const double m = std::sqrt(v[0] * v[0] + v[2] * v[2]);
          (s.alpha1()(i, 0, k) < 0.5 ? ua : uw) = std::max(s.alpha1()(i, 0, k) < 0.5 ? ua : uw, m);
        }
    }
    std::printf(
        "breathing bed, depth %.3f m (eps %.0e, period 0.2 s), %ld steps to %.2f s: displacement speed U = "
        "%.3e m/s; max|u| air %.3e m/s (%.1f U), water %.3e m/s (%.1f U); volume rel change %.2e\n",
        depth, eps, s.steps(), s.time(), U, ua, ua / U, uw, uw / U, s.water_volume() / v0 - 1);
    // 10 U: the local speed next to the bed is 3 U (above); the rest is margin. Before the fix of the
    // film weight (compute_body) the air reached 1.2e3 U.
    EXPECT_LT(ua, 10 * U);
    EXPECT_LT(uw, 10 * U);
    EXPECT_NEAR(s.water_volume() / v0, 1.0, 1e-6);  // acceptance criterion: water volume conserved to 1e-6
  }
}

// Lid-driven cavity, Re = U L / ν = 100, against Ghia, Ghia & Shin (1982) Tables I and II.
TEST(FluidVerification, LidDrivenCavityRe100Ghia) {
  const int n = 32;
  FluidConfig c;
  c.grid = Grid::box({n, 1, n}, {1.0, 1.0 / n, 1.0});
  c.bc = Boundaries::closed_box();
  c.bc.at(1, 0).kind = c.bc.at(1, 1).kind = BcKind::kPeriodic;
  c.bc.at(2, 1).wall_velocity = {1.0, 0.0, 0.0};  // lid
  c.water = {1.0, 0.01};
  c.air = {1.0, 0.01};  // one fluid: α_1 = 1 everywhere anyway
  c.gravity = {0, 0, 0};
  c.dt.max_dt = 1.0;
  FluidSolver s(c);
  s.set_alpha1([](double, double, double) { return 1.0; });
  s.advance_to(15.0);  // steady by t ≈ 10 L/U at Re = 100
  const auto gu = read_csv2("tests/solver/fluid/data/ghia_1982_re100_u_vertical.csv");
  const auto gv = read_csv2("tests/solver/fluid/data/ghia_1982_re100_v_horizontal.csv");
  double eu = 0, ev = 0;
  for (auto [y, u] : gu) eu = std::max(eu, std::abs(s.velocity_at({0.5, 0.5 / n, y})[0] - u));
  for (auto [x, v] : gv) ev = std::max(ev, std::abs(s.velocity_at({x, 0.5 / n, 0.5})[2] - v));
  std::printf("cavity Re=100 %dx%d, t=%.1f: max |u - Ghia| = %.4f U, max |v - Ghia| = %.4f U\n", n, n,
              s.time(), eu, ev);
  EXPECT_LT(eu, 0.02);  // acceptance criterion: centre-lines within 0.02 U_lid of Ghia et al. (1982)
  EXPECT_LT(ev, 0.02);
}

// Martin & Moyce (1952) dam break, n² = 2, on the 210 × 105 grid of the 0.6 × 0.3 m tank (40 cells over the
// column height 2a = 0.1143 m).
TEST(FluidVerification, DamBreakMartinMoyce) {
  using cases::DamBreak;
  FluidSolver s(DamBreak::config(210, 105));
  DamBreak::initialise(s);
  const double v0 = s.water_volume();
  std::vector<std::pair<double, double>> H, H2, Z;
  double amin = 0, amax = 1;
  H.emplace_back(0.0, DamBreak::residual_height(s));
  H2.emplace_back(0.0, DamBreak::residual_height(s, 1));
  Z.emplace_back(0.0, DamBreak::front(s));
  while (DamBreak::tau(s.time()) < 2.1 || DamBreak::T(s.time()) < 3.2) {
    const StepReport r = s.advance();
    amin = std::min(amin, r.vof.alpha_min);
    amax = std::max(amax, r.vof.alpha_max);
    H.emplace_back(DamBreak::tau(s.time()), DamBreak::residual_height(s));
    H2.emplace_back(DamBreak::tau(s.time()), DamBreak::residual_height(s, 1));
    Z.emplace_back(DamBreak::T(s.time()), DamBreak::front(s));
  }
  const auto mh = read_csv2("tests/solver/fluid/data/martin_moyce_1952_n2_height.csv");
  const auto mf = read_csv2("tests/solver/fluid/data/martin_moyce_1952_n2_front.csv");
  double worst_h = 0, worst_h2 = 0, worst_early = 0;
  std::printf("dam break 210x105: %ld steps to t = %.4f s\n  tau   H_exp  H_wall  err  |  H_2nd  err\n",
              s.steps(), s.time());
  for (auto [tau, h] : mh) {
    if (tau > 2.0) break;
    const double hs = interp(H, tau), e = hs / h - 1;
    const double hs2 = interp(H2, tau), e2 = hs2 / h - 1;
    worst_h = std::max(worst_h, std::abs(e));
    worst_h2 = std::max(worst_h2, std::abs(e2));
    if (tau <= 1.3) worst_early = std::max(worst_early, std::abs(e));
    std::printf("  %.2f  %.3f  %.3f  %+.1f%%  |  %.3f  %+.1f%%\n", tau, h, hs, 100 * e, hs2, 100 * e2);
  }
  std::printf("  T     Z_exp  Z_sim  lead\n");
  double lead_min = 1e9, lead_max = -1e9;
  for (auto [T, z] : mf) {
    if (T > 3.0) break;
    const double zs = interp(Z, T), e = zs / z - 1;
    if (T >= 1.0) {
      lead_min = std::min(lead_min, e);
      lead_max = std::max(lead_max, e);
    }
    std::printf("  %.2f  %.2f   %.3f  %+.1f%%\n", T, z, zs, 100 * e);
  }
  // interFoam (OpenFOAM 1912) on the same grid, geometry and fluids:
  // bench/openfoam/run_interfoam_dam_break.sh stored its time series in bench/openfoam/data/ (t, tau, H, T,
  // Z).
  std::vector<std::pair<double, double>> ofH, ofZ;
  for (const auto& r :
       grainflow::fluid::testing::read_csv("bench/openfoam/data/interfoam_dam_break_210x105.csv")) {
    ofH.emplace_back(r[1], r[2]);
    ofZ.emplace_back(r[3], r[4]);
  }
  double worst_of_z = 0, worst_of_h = 0;
  std::printf("  vs interFoam, same grid:  T  Z_interFoam  Z_sim  |  tau  H_interFoam  H_sim\n");
  for (double x = 0.5; x <= 3.0 + 1e-9; x += 0.5) {
    const double zo = interp(ofZ, x), zs = interp(Z, x);
    const double ho = x <= 2.0 ? interp(ofH, x) : 0.0, hs = x <= 2.0 ? interp(H, x) : 0.0;
    worst_of_z = std::max(worst_of_z, std::abs(zs / zo - 1));
    if (x <= 2.0) worst_of_h = std::max(worst_of_h, std::abs(hs / ho - 1));
    std::printf("    %.1f  %.3f  %.3f  |  %.1f  %.3f  %.3f\n", x, zo, zs, x, ho, hs);
  }
  std::printf("  worst |Z - Z_interFoam| = %.1f%% (T <= 3), worst |H - H_interFoam| = %.1f%% (tau <= 2)\n",
              100 * worst_of_z, 100 * worst_of_h);
  EXPECT_LT(worst_of_z, 0.05);  // acceptance criterion: front within 5 % of interFoam on the same grid
  const double dv = s.water_volume() / v0 - 1;
  std::printf(
      "  worst |H error| (tau <= 2) = %.1f%% (wall column), %.1f%% (second column); front lead for 1 <= T <= "
      "3 "
      "in [%.1f%%, %.1f%%], volume %.1e, alpha_1 in [%.1e, 1+%.1e]\n",
      100 * worst_h, 100 * worst_h2, 100 * lead_min, 100 * lead_max, dv, amin, amax - 1);
  // Residual height against Martin & Moyce (1952), τ <= 2, on this grid: within 5 % in the wall column (where
  // the experiment read it) and in the second one. 5 % is the criterion docs/fluid.md argues for: the
  // experiment's own scatter and the early fall of an instantaneous release (the measured worst, about
  // −4.4 % at τ = 1.84, has the sign of the front lead); interFoam on the same grid misses 3 % one column
  // from the wall too, and at 420 × 210 (FluidSlow.DamBreakMartinMoyce420x210) the worst error falls to
  // −3.7 %, so it shrinks with the grid. Below τ = 1.3 the column is within 3 %.
  EXPECT_LT(worst_h, 0.05);      // wall column, τ <= 2
  EXPECT_LT(worst_h2, 0.05);     // second column, τ <= 2
  EXPECT_LT(worst_early, 0.03);  // wall column, τ <= 1.3: a regression guard at the measured accuracy
  // Front: reported, not tuned. Simulations with an instantaneous release lead the experiment by ~5–15 %
  // (the gate took time to lift); this only guards against a broken front (lagging, or far ahead).
  EXPECT_GT(lead_min, -0.02);
  EXPECT_LT(lead_max, 0.30);
  EXPECT_LT(std::abs(dv), 1e-6);  // acceptance criterion: volume conserved (no water reaches the open top)
  EXPECT_GE(amin, -1e-6);
  EXPECT_LE(amax, 1 + 1e-6);
}

// Decaying Taylor–Green vortex (periodic x–z, ν = 0.1), u = sin x cos z F, w = −cos x sin z F, F = e^{−2νt}:
// the L2 velocity error at t = 1 with Δt ∝ h² falls at second order (central viscous and pressure terms,
// TVD advection which is second order in smooth regions, first-order Euler in time with Δt ∝ h²).
TEST(FluidVerification, TaylorGreenSecondOrder) {
  const double nu = 0.1, L = 2 * std::numbers::pi, t_end = 1.0;
  std::vector<double> err;
  for (int n : {16, 32, 64}) {
    FluidConfig c;
    c.grid = Grid::box({n, 1, n}, {L, L / n, L});
    for (int d = 0; d < 3; ++d) c.bc.at(d, 0).kind = c.bc.at(d, 1).kind = BcKind::kPeriodic;
    c.water = c.air = {1.0, nu};
    c.gravity = {0, 0, 0};
    FluidSolver s(c);
    s.set_alpha1([](double, double, double) { return 1.0; });
    s.set_velocity([](double x, double, double z) {
      return Vec3{std::sin(x) * std::cos(z), 0.0, -std::cos(x) * std::sin(z)};
    });
    const double h = L / n, dt0 = 0.6 * h * h;  // Δt ν λ_max = 0.48 < 1 (stable), Courant <= 0.5
    const int steps = static_cast<int>(std::ceil(t_end / dt0));
    const double dt = t_end / steps;
    for (int q = 0; q < steps; ++q) s.step(dt);
    const double F = std::exp(-2 * nu * t_end);
    double e2 = 0;
    const FaceVector& u = s.face_velocity();
    for (int k = 0; k < n; ++k)
      for (int i = 0; i < n; ++i) {
        const double xf = i * h, xc = (i + 0.5) * h, zf = k * h, zc = (k + 0.5) * h;
        const double eu = u.comp[0](i, 0, k) - std::sin(xf) * std::cos(zc) * F;
        const double ew = u.comp[2](i, 0, k) + std::cos(xc) * std::sin(zf) * F;
        e2 += eu * eu + ew * ew;
      }
    err.push_back(std::sqrt(e2 / (2.0 * n * n)));
    std::printf("Taylor-Green n=%d: %d steps, L2 velocity error %.3e\n", n, steps, err.back());
  }
  const double p1 = std::log2(err[0] / err[1]), p2 = std::log2(err[1] / err[2]);
  std::printf("Taylor-Green observed order: %.2f (16->32), %.2f (32->64)\n", p1, p2);
  EXPECT_GT(p2, 1.8);  // expected 2 (see above); 1.8 allows for the limiter's clipping at the extrema
}

// CSF surface tension: a 2-D drop (cylinder, radius R = 8 cells) at rest has the Laplace jump Δp = σ/R.
TEST(FluidVerification, LaplacePressureJumpCsf) {
  const int n = 32;
  const double R = 0.25, sigma = 1.0, mu = 0.1;
  FluidConfig c;
  c.grid = Grid::box({n, 1, n}, {1, 1.0 / n, 1});
  c.bc = Boundaries::closed_box();
  c.bc.at(1, 0).kind = c.bc.at(1, 1).kind = BcKind::kPeriodic;
  c.water = c.air = {1.0, mu};
  c.gravity = {0, 0, 0};
  c.sigma = sigma;
  FluidSolver s(c);
  s.set_alpha1_indicator(
      [&](double x, double, double z) { return (x - 0.5) * (x - 0.5) + (z - 0.5) * (z - 0.5) < R * R; }, 8);
  s.set_hydrostatic_pressure();
  for (int q = 0; q < 200; ++q) s.advance();
  const double dp = s.cell_pressure(n / 2, 0, n / 2) - s.cell_pressure(1, 0, 1);
  std::printf(
      "Laplace drop R=%d cells: dp = %.4f, sigma/R = %.4f (err %+.2f%%), spurious max|u| = %.2e (%.1e "
      "sigma/mu)\n",
      static_cast<int>(R * n), dp, sigma / R, 100 * (dp * R / sigma - 1), s.max_speed(),
      s.max_speed() * mu / sigma);
  EXPECT_NEAR(dp * R / sigma, 1.0, 0.05);  // Laplace (Young–Laplace in 2-D): Δp = σ/R, 5 % at R = 8 cells
  EXPECT_LT(s.max_speed() * mu / sigma,
            1e-2);  // spurious currents: capillary number < 1e-2 (typical CSF level)
}
