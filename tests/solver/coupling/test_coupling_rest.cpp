// Coupling verification: the momentum exchange balance, and a submerged column at rest behind the closed
// gate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "coupling_test_util.hpp"
#include "grainflow/solver/dem/packing.hpp"

namespace grainflow::coupling {
namespace {

double norm(const fluid::Vec3& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// Grains thrown through still water without gravity or contacts: the drag the grains receive, integrated
// over every DEM sub-step, equals minus the source the fluid receives (to 1e-10 relative: round-off), and it
// is the grains' actual momentum change (up to the half step of velocity Verlet at the end).
TEST(CouplingBalance, DragOnGrainsEqualsMinusFluidSource) {
  const double L = 0.008, h = 0.001, r = 2.5e-4;
  dem::ParticleStore grains;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(0.003, 0.005), vel(-0.05, 0.05);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const std::size_t s = grains.add(static_cast<std::uint32_t>(3 * i + j),
                                       {0.002 + 0.002 * i, 0.004, 0.002 + 0.002 * j}, r, 2500.0);
      grains.set_velocity(s, {vel(rng), vel(rng), vel(rng)});
    }
  const dem::MaterialSet mats = test::glass_set();
  dem::EngineConfig ecfg = test::box_engine(L, L, L, true, 1.0, 0.0);
  ecfg.dt = 0.125 * dem::rayleigh_time(r, mats.grains[0]);
  dem::Engine engine(ecfg, mats, grains);
  fluid::Boundaries bc;
  for (int d = 0; d < 3; ++d) bc.at(d, 0).kind = bc.at(d, 1).kind = fluid::BcKind::kPeriodic;
  fluid::FluidSolver water(test::box_fluid(L, L, L, h, bc, {1000.0, 1e-3}, {1.0, 1e-5}, 0.0));
  water.set_alpha1([](double, double, double) { return 1.0; });
  CfdDemCoupling coupling(engine, water, CouplingConfig{});

  const fluid::Vec3 p0 = {engine.momentum().x, engine.momentum().y, engine.momentum().z};
  int steps = 0;
  while (coupling.time() < 0.02) {
    coupling.step();
    ++steps;
  }
  const MomentumLedger& m = coupling.ledger();
  const fluid::Vec3 p1 = {engine.momentum().x, engine.momentum().y, engine.momentum().z};
  const double scale = norm(m.drag_on_grains);
  ASSERT_GT(scale, 0.1 * norm(p0));  // the drag did change the grains' momentum substantially
  double balance = 0.0, actual = 0.0;
  for (int d = 0; d < 3; ++d) {
    balance = std::max(balance, std::fabs(m.drag_on_grains[d] + m.drag_source_on_fluid[d]) / scale);
    actual =
        std::max(actual, std::fabs((p1[d] - p0[d]) - m.drag_on_grains[d] - m.pressure_on_grains[d]) / scale);
  }
  std::printf(
      "%d CFD steps: |drag on grains| %.4e N s, action-reaction residual %.2e, grain momentum change vs "
      "drag + pressure force %.2e, implicit correction %.3e N s\n",
      steps, scale, balance, actual, norm(m.drag_source_on_fluid) > 0 ? norm(m.implicit_correction) : 0.0);
  EXPECT_LT(balance, 1e-10);  // 1e-10 relative: round-off
  // Velocity Verlet applies the last force evaluation only half: the residual is ~ dt_DEM |F| / |sum F dt|,
  // about 1 / (2 x number of DEM steps) at most.
  EXPECT_LT(actual, 1e-3);
}

// A column packed behind the closed gate, then covered with water: hydrostatic pore pressure, grains at rest,
// no spurious flow.
TEST(CouplingRest, SubmergedColumnStaysAtRest) {
  dem::PackingConfig pc;
  pc.diameter = 0.0024;
  pc.column_length = 0.024;
  pc.column_height = 0.036;
  pc.width = 0.012;
  pc.grain = dem::Material{"glass", 2500.0, 5e7, 0.45};
  pc.wall = pc.grain;
  // e = 0.5 instead of the beads' 0.9: the elastic ringing of the packed column dies out sooner (this test
  // is about the fluid coupling, not the beads).
  pc.grain_grain = dem::Interaction{0.5, 0.4, 0.0};
  pc.grain_wall = dem::Interaction{0.5, 0.4, 0.0};
  pc.dt = 0.125 * dem::rayleigh_time(0.5 * pc.diameter, pc.grain);
  pc.skin = 0.25 * pc.diameter;
  pc.seed = 3;
  // Dry, these 2.4 mm grains keep ringing at ~6e-4 m/s after the packer's restore phase; accept 1e-3 (the
  // bound this test then asks of the submerged column).
  pc.speed_tolerance = 1e-3;
  pc.threads = 1;
  const dem::PackingResult packed = dem::pack_column(pc);
  std::printf(
      "packed %zu grains, phi %.3f, surface %.4f m, settled %d (fill %llu + restore %llu steps, KE ratio "
      "%.2e, max speed %.2e m/s, at rest check %.2e m/s)\n",
      packed.particles.size(), packed.phi, packed.surface_height, packed.settled ? 1 : 0,
      static_cast<unsigned long long>(packed.fill_steps),
      static_cast<unsigned long long>(packed.restore_steps), packed.final_kinetic_ratio, packed.max_speed,
      packed.rest_max_speed);
  ASSERT_TRUE(packed.settled);

  const double h = 0.0075, L = 0.06, H = 0.06, depth = 0.05, rho_w = 1000.0, g = 9.81;
  dem::EngineConfig ecfg = dem::packing_engine_config(pc);
  ecfg.tank.length = L;
  ecfg.tank.height = H;
  dem::Engine engine(ecfg, dem::packing_materials(pc, false), packed.particles);
  fluid::FluidConfig fc =
      test::box_fluid(L, pc.width, H, h, fluid::Boundaries::open_tank(), {rho_w, 1e-3}, {1.0, 1.8e-5}, g);
  fluid::FluidSolver water(fc);
  water.set_alpha1_indicator([depth](double, double, double z) { return z < depth; });
  water.set_hydrostatic_pressure();
  CfdDemCoupling coupling(engine, water, CouplingConfig{});
  for (const auto& w : coupling.warnings()) std::printf("warning: %s\n", w.c_str());

  coupling.advance_to(0.3);
  const double vmax = engine.max_speed();
  const fluid::Grid& gr = water.grid();
  // Water speed (cells with alpha_1 > 1/2) and the vertical pore-pressure gradient between vertically
  // adjacent cells of the bed (behind the gate, below the bed surface): hydrostatic means rho_w g.
  double umax = 0.0, air_max = 0.0, worst = 0.0;
  int pairs = 0;
  for (int k = 0; k < gr.n[2]; ++k)
    for (int j = 0; j < gr.n[1]; ++j)
      for (int i = 0; i < gr.n[0]; ++i) {
        const fluid::Vec3 u = water.cell_velocity(i, j, k);
        const double speed = norm(u);
        (water.alpha1()(i, j, k) > 0.5 ? umax : air_max) =
            std::max(water.alpha1()(i, j, k) > 0.5 ? umax : air_max, speed);
        if (k + 1 >= gr.n[2] || gr.center(0, i) > pc.column_length ||
            gr.center(2, k + 1) > packed.surface_height)
          continue;
        const double dpdz = (water.cell_pressure(i, j, k + 1) - water.cell_pressure(i, j, k)) / gr.h[2];
        worst = std::max(worst, std::fabs(-dpdz - rho_w * g) / (rho_w * g));
        ++pairs;
      }
  std::printf(
      "after 0.3 s: max grain speed %.2e m/s, max water speed %.2e m/s (air %.2e m/s), pore pressure "
      "gradient vs rho_w g over %d cell pairs of the bed: max rel.err %.2e; cost dem %.2f s, void "
      "fraction %.3f s, forces %.3f s, fluid %.3f s\n",
      vmax, umax, air_max, pairs, worst, coupling.cost().dem_s, coupling.cost().void_fraction_s,
      coupling.cost().forces_s, coupling.cost().fluid_s);
  ASSERT_GT(pairs, 0);
  EXPECT_LT(vmax, 1e-3);  // acceptance criterion: grains stay at rest (max speed < 1e-3 m/s)
  EXPECT_LT(umax, 1e-3);  // no spurious flow in the water
  // Nor in the air (the same 1e-3 m/s bound as for the water). The grains' residual motion (~5e-5 m/s) makes
  // alpha_f breathe; with the arithmetic-mean face density the air above picks up ~2.8e-2 m/s from the
  // weight of the thin water film in the top cell row placed above the cell centres
  // (FluidSolver::compute_body weighs the water between the centres instead: docs/fluid.md; reproduced
  // without grains by FluidVerification.BreathingBedNoSpuriousAirFlow).
  EXPECT_LT(air_max, 1e-3);
  // Hydrostatic pore pressure: the balanced-force scheme makes still water with a varying alpha_f an exact
  // discrete equilibrium; 1e-3 allows for the pressure-solver tolerance and the grains' residual motion.
  EXPECT_LT(worst, 1e-3);
}

}  // namespace
}  // namespace grainflow::coupling
