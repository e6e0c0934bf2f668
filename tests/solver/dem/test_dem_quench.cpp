// The packing's quench (quench.hpp): the rule grain by grain, and what it does to a grain that bounces and to
// one that falls.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/quench.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

TEST(DemQuench, AGrainMovingAgainstItsForceIsStoppedAndSoIsASpinAgainstItsTorque) {
  ParticleStore p;
  for (std::uint32_t i = 0; i < 4; ++i) p.add(i, {0.001 * i, 0.0, 0.0}, 4e-4, 2500.0);
  auto set = [&](std::size_t i, Vec3 v, Vec3 f, Vec3 w, Vec3 t) {
    p.vx[i] = v.x, p.vy[i] = v.y, p.vz[i] = v.z, p.fx[i] = f.x, p.fy[i] = f.y, p.fz[i] = f.z;
    p.wx[i] = w.x, p.wy[i] = w.y, p.wz[i] = w.z, p.tx[i] = t.x, p.ty[i] = t.y, p.tz[i] = t.z;
  };
  set(0, {1.0, 2.0, 0.0}, {-3.0, 1.0, 0.0}, {0.0, 0.0, 5.0}, {0.0, 0.0, 1.0});   // F.v = -1: stopped
  set(1, {0.0, 0.0, -1.0}, {0.0, 1.0, -1.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});  // F.v = 1: falls on
  set(2, {1.0, 0.0, 0.0}, {0.0, 0.0, -1.0}, {0.0, 2.0, 0.0}, {0.0, 0.0, 0.0});   // F.v = 0: rolls on
  set(3, {1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 2.0, 0.0}, {0.0, -1.0, 0.0});   // spin against torque
  EXPECT_EQ(stop_grains_moving_against_their_force(p), 2u);
  EXPECT_EQ(p.vx[0], 0.0);
  EXPECT_EQ(p.vy[0], 0.0);
  EXPECT_EQ(p.wz[0], 5.0);  // its spin turns with its torque: kept
  EXPECT_EQ(p.vz[1], -1.0);
  EXPECT_EQ(p.vx[2], 1.0);
  EXPECT_EQ(p.wy[2], 2.0);
  EXPECT_EQ(p.vx[3], 1.0);
  EXPECT_EQ(p.wy[3], 0.0);
}

// A grain dropped 0.5 mm onto the floor with e = 0.99, quenched every 10 steps: while it falls its force
// (gravity) points along its velocity, so it falls exactly as the grain left alone (bitwise, to the step
// before it lands); at the impact the floor pushes against its velocity and it is stopped, where the grain
// left alone bounces back to e^2 = 98 % of its drop (Hertz impact with viscous damping: the restitution
// test of test_dem_impact).
TEST(DemQuench, AFallingGrainFallsFreelyAndLandsWithoutABounce) {
  EngineConfig c;
  c.dt = 2e-6;
  c.threads = 1;
  c.tank.length = c.tank.width = c.tank.height = 0.01;
  c.tank.periodic_y = false;
  const double r = 4e-4, drop = 5e-4;
  ParticleStore one;
  one.add(0, {0.005, 0.005, r + drop}, r, 2500.0);
  Engine left_alone(c, glass_set(0.99), one), quenched(c, glass_set(0.99), one);
  const double fall_s = std::sqrt(2.0 * drop / 9.81);
  const auto fall_steps = static_cast<std::uint64_t>(fall_s / c.dt);
  std::uint64_t step = 0;
  double before_landing = 0.0;  // the two grains' largest speed difference before the first contact
  double top_after_alone = 0.0, top_after_quenched = 0.0;
  while (step < 3 * fall_steps) {
    left_alone.run(10);
    quenched.run(10);
    stop_grains_moving_against_their_force(quenched.particles());
    step += 10;
    const ParticleStore &a = left_alone.particles(), &q = quenched.particles();
    if (a.z[0] - r > 1e-5 && step < fall_steps)
      before_landing = std::max(before_landing, std::fabs(a.vz[0] - q.vz[0]));
    if (step > fall_steps + fall_steps / 2) {  // well after the first impact
      top_after_alone = std::max(top_after_alone, a.z[0] - r);
      top_after_quenched = std::max(top_after_quenched, q.z[0] - r);
    }
  }
  const ParticleStore& q = quenched.particles();
  std::printf(
      "drop %.2e m: falling, |v_quenched - v_alone| <= %.1e m/s; after the impact the grain left alone rises "
      "to %.3e m (e^2 drop %.3e), the quenched one to %.2e m; its speed at the end %.2e m/s\n",
      drop, before_landing, top_after_alone, 0.99 * 0.99 * drop, top_after_quenched, std::fabs(q.vz[0]));
  EXPECT_EQ(before_landing, 0.0);
  EXPECT_GT(top_after_alone, 0.9 * drop);  // it bounced (e^2 = 0.98 of the drop, less the rise's part seen)
  // Stopped at the impact: it rests on the floor, its Hertz overlap under its weight a few um (the 1e-6 m
  // bound is half a percent of the drop).
  EXPECT_LT(top_after_quenched, 1e-6);
  EXPECT_LT(std::fabs(q.vz[0]), 1e-3);
}
