// Golden regression of the CFD-DEM coupling: a tiny submerged box (192 grains of 0.5 mm in a periodic slab,
// water to 6 mm with air above, so that part of the grains start in air and fall through the free surface)
// run for 12 adaptive CFD steps with DEM sub-steps. The final grains (state and histories), the fluid fields
// (water fraction, void fraction, dynamic pressure, face velocities, ghosts included), the coupling's void
// fraction and its momentum ledger are compared bit for bit with tests/solver/golden/data. References:
// tests/solver/golden/regenerate.sh.
#include <gtest/gtest.h>

#include "../golden/golden_state.hpp"
#include "coupling_test_util.hpp"

namespace grainflow::coupling {
namespace {

struct GoldenTank {
  static constexpr double L = 0.012, W = 0.002, H = 0.012, h = 0.001, r = 2.5e-4;
  dem::Engine engine;
  fluid::FluidSolver water;
  CfdDemCoupling coupling;

  static dem::ParticleStore grains() {
    dem::ParticleStore p;
    std::uint32_t id = 0;
    for (int k = 0; k < 8; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 8; ++i) {
          // 0.6 mm apart with a small shear of the lattice, so that the rows are not all alike
          const std::size_t s = p.add(
              id++, {0.003 + 0.0006 * i + 2e-5 * k, 0.0003 + 0.00065 * j, 0.0030 + 0.0006 * k + 1e-5 * i}, r,
              2500.0);
          p.set_velocity(s, {0.01 * (i - 3.5), 0.0, -0.02});
        }
    return p;
  }
  static dem::EngineConfig engine_config() {
    const dem::MaterialSet mats = test::glass_set();
    dem::EngineConfig c = test::box_engine(L, W, H, true, 1.0);
    c.dt = 0.125 * dem::rayleigh_time(r, mats.grains[0]);
    return c;
  }
  static fluid::FluidSolver fluid() {
    fluid::FluidSolver f(
        test::box_fluid(L, W, H, h, fluid::Boundaries::open_tank(), {1000.0, 1e-3}, {1.0, 1.8e-5}));
    f.set_alpha1([](double, double, double z) { return z < 0.006 ? 1.0 : 0.0; });
    f.set_hydrostatic_pressure();
    return f;
  }
  GoldenTank()
      : engine(engine_config(), test::glass_set(), grains()), water(fluid()), coupling(engine, water, {}) {}
};

std::vector<double> vec3(const fluid::Vec3& v) {
  return {v[0], v[1], v[2]};
}

}  // namespace

TEST(CouplingGolden, FinalStateOfATinySubmergedBoxMatchesTheReferenceBitwise) {
  GoldenTank t;
  for (int s = 0; s < 12; ++s) t.coupling.step();
  ASSERT_GT(t.engine.max_speed(), 1e-2) << "the grains should be moving";
  ASSERT_GT(t.engine.stats().steps, 100u) << "the CFD steps should hold many DEM sub-steps";
  grainflow::test::GoldenRecord rec;
  grainflow::test::add_engine_state(rec, t.engine, "grains.");
  const dem::ParticleStore& p = t.engine.particles();
  rec.add("grains.drag_beta_by_slot", p.held_beta);
  rec.add("fluid.alpha1", t.water.alpha1().raw());
  rec.add("fluid.void_fraction", t.water.void_fraction().raw());
  rec.add("fluid.dynamic_pressure", t.water.dynamic_pressure().raw());
  for (std::size_t d = 0; d < 3; ++d)
    rec.add("fluid.face_velocity." + std::to_string(d), t.water.face_velocity().comp[d].raw());
  rec.add("fluid.time", {t.water.time()});
  rec.add("coupling.void_fraction", t.coupling.void_fraction());
  const MomentumLedger& l = t.coupling.ledger();
  rec.add("ledger.drag_on_grains", vec3(l.drag_on_grains));
  rec.add("ledger.drag_source_on_fluid", vec3(l.drag_source_on_fluid));
  rec.add("ledger.implicit_correction", vec3(l.implicit_correction));
  rec.add("ledger.pressure_on_grains", vec3(l.pressure_on_grains));
  grainflow::test::expect_matches_golden(rec, "coupling_submerged_box");
}

}  // namespace grainflow::coupling
