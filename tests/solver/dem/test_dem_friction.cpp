// Verification: Coulomb friction in oblique impacts, and a sphere rolling or sliding down an incline.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/engine_state.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

constexpr double kR = 4e-4;

struct Oblique {
  double jt = 0.0;          // tangential impulse on the grain (N s), m (vt_in - vt_out)
  double fn_impulse = 0.0;  // sum |Fn| dt (N s)
  double max_cone = 0.0;    // max kt |shear| / (mu |Fn|) seen: the capped spring part of Ft
};

// One grain onto the floor with normal speed vn and tangential speed vt (no gravity), mu = 0.3, e = 0.9.
Oblique oblique_impact(double vn, double vt, double mu) {
  const double dt = 1e-8;
  EngineConfig cfg = free_space(dt);
  ParticleStore p;
  p.add(0, {0.025, 0.025, kR + 1e-5}, kR, 2500.0);
  p.set_velocity(0, {vt, 0.0, -vn});
  Engine eng(cfg, glass_set(0.9, mu, mu), std::move(p));
  const double m = eng.particles().mass[0];
  const double g_eff = PairTable(glass_set(0.9, mu, mu)).wall(0).g_eff;
  Oblique o;
  bool started = false;
  for (int s = 0; s < 100000; ++s) {
    eng.step();
    const ParticleStore& q = eng.particles();
    if (q.z[0] < kR) {
      started = true;
      const double fn = q.fz[0];
      o.fn_impulse += std::fabs(fn) * dt;
      // LIGGGHTS tangential_model_history caps the spring, kt |shear| <= mu |Fn|; the dashpot added on
      // sticking steps is not capped (so |Ft| itself may briefly exceed mu |Fn|, as in LIGGGHTS).
      const ContactHistory wh = eng.wall_history(0, 0);
      const double* sh = wh.shear;
      const double kt = 8.0 * g_eff * std::sqrt(kR * (kR - q.z[0]));
      const double spring = kt * std::sqrt(sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2]);
      if (fn != 0.0) o.max_cone = std::max(o.max_cone, spring / (mu * std::fabs(fn)));
    } else if (started) {
      break;
    }
  }
  o.jt = m * (vt - eng.particles().vx[0]);
  return o;
}

}  // namespace

TEST(DemOblique, GrossSlidingTangentialImpulseIsMuTimesNormal) {
  const double mu = 0.3, vn = 0.5;
  // rigid-body bound for sliding throughout: vt > 7/2 mu (1+e) vn; take 5x that
  const double vt = 5.0 * 3.5 * mu * 1.9 * vn;
  const Oblique o = oblique_impact(vn, vt, mu);
  // tolerance 1% (the DEM acceptance criterion): Coulomb, |Ft| = mu |Fn| during the whole contact
  EXPECT_LT(report("gross sliding: J_t vs mu*int|Fn|dt (N s)", mu * o.fn_impulse, o.jt, 0.01, "Coulomb"),
            0.01);
  EXPECT_LE(o.max_cone, 1.0 + 1e-9) << "spring force exceeded mu |Fn|";
}

TEST(DemOblique, LowIncidenceSticksBelowTheCone) {
  const double mu = 0.3, vn = 0.5;
  const double vt = 0.1 * 3.5 * mu * 1.9 * vn;  // well inside the sticking regime
  const Oblique o = oblique_impact(vn, vt, mu);
  std::printf("sticking: J_t / (mu int|Fn|dt) = %.4f (< 1 expected), max |Ft|/(mu|Fn|) = %.4f\n",
              o.jt / (mu * o.fn_impulse), o.max_cone);
  EXPECT_LT(o.jt, 0.9 * mu * o.fn_impulse);  // friction not saturated on average: the contact stuck
  EXPECT_LE(o.max_cone, 1.0 + 1e-9);         // Coulomb cap never exceeded
  EXPECT_GT(o.jt, 0.0);
}

TEST(DemOblique, TangentialImpulseSaturatesMonotonically) {
  const double mu = 0.3, vn = 0.5;
  double prev = 0.0;
  for (double f : {0.1, 0.3, 0.6, 1.2, 2.5}) {
    const Oblique o = oblique_impact(vn, f * 3.5 * mu * 1.9 * vn, mu);
    const double ratio = o.jt / (mu * o.fn_impulse);
    std::printf("vt / (7/2 mu (1+e) vn) = %.1f: J_t / (mu int|Fn|dt) = %.4f\n", f, ratio);
    // 1%: the uncapped tangential dashpot of sticking steps (LIGGGHTS) lets J_t exceed mu int|Fn| slightly
    EXPECT_GE(ratio, prev - 0.01);
    EXPECT_LE(ratio, 1.01);
    prev = ratio;
  }
  EXPECT_GT(prev, 0.99);
}

namespace {

// A grain on the floor under gravity tilted by theta (equivalent to an incline): returns the acceleration
// along the slope from the velocity between t = 0.01 s and t = 0.05 s, and the slip ratio w r / v.
std::pair<double, double> incline(double theta, double mu) {
  const double g = 9.81;
  EngineConfig cfg = free_space(2e-6, 0.05);
  cfg.gravity = {g * std::sin(theta), 0.0, -g * std::cos(theta)};
  cfg.tank.end_walls = false;
  const MaterialSet set = glass_set(0.5, mu, mu);
  const PairTable table(set);
  // static overlap: m g cos(theta) = 4/3 Y* sqrt(r) d^(3/2)
  const double m = 2500.0 * 4.0 / 3.0 * M_PI * kR * kR * kR;
  const double d0 =
      std::pow(m * g * std::cos(theta) / (4.0 / 3.0 * table.wall(0).y_eff * std::sqrt(kR)), 2.0 / 3.0);
  ParticleStore p;
  p.add(0, {0.005, 0.025, kR - d0}, kR, 2500.0);
  Engine eng(cfg, set, std::move(p));
  eng.run(5000);
  const double v1 = eng.particles().vx[0];
  eng.run(20000);
  const double v2 = eng.particles().vx[0];
  const double a = (v2 - v1) / (20000 * 2e-6);
  return {a, eng.particles().wy[0] * kR / v2};
}

}  // namespace

// The engine reads a wall slot's history only where a per-grain byte says it may be non-zero
// (engine.hpp, wall_held_). Exact expectations: the spring is non-zero during a sliding contact and exactly
// zero once the grain has left the floor (LIGGGHTS clears it when the surfaces part), also in an engine
// restored from the state of the contact's last step (its first force evaluation has no contact).
TEST(DemOblique, FloorHistoryIsClearedWhenTheGrainLeavesAlsoAfterARestore) {
  const double dt = 1e-8, mu = 0.3;
  EngineConfig cfg = free_space(dt);
  ParticleStore p;
  p.add(0, {0.025, 0.025, kR + 1e-5}, kR, 2500.0);
  p.set_velocity(0, {1.0, 0.0, -0.5});
  const MaterialSet mats = glass_set(0.9, mu, mu);
  auto spring = [](const Engine& e) {
    const ContactHistory h = e.wall_history(0, 0);
    return std::fabs(h.shear[0]) + std::fabs(h.shear[1]) + std::fabs(h.shear[2]);
  };
  // The step after which the grain has left the floor.
  Engine eng(cfg, mats, ParticleStore(p));
  int s = 0;
  bool touched = false;
  for (; s < 100000; ++s) {
    eng.step();
    if (eng.particles().z[0] < kR) {
      touched = true;
      EXPECT_GT(spring(eng), 0.0) << "step " << s;
    } else if (touched) {
      break;
    }
  }
  ASSERT_TRUE(touched);
  ASSERT_GE(eng.particles().z[0], kR) << "the grain did not leave the floor";
  EXPECT_EQ(spring(eng), 0.0);
  // Again to the contact's last step, through a saved state.
  Engine before(cfg, mats, ParticleStore(p));
  before.run(static_cast<std::uint64_t>(s));
  ASSERT_LT(before.particles().z[0], kR);
  ASSERT_GT(spring(before), 0.0);
  Engine restored(cfg, mats, ParticleStore(p));
  restored.restore_state(before.capture_state());
  restored.step();
  EXPECT_GE(restored.particles().z[0], kR);
  EXPECT_EQ(spring(restored), 0.0);
  EXPECT_EQ(restored.particles().vx[0], eng.particles().vx[0]);
}

TEST(DemIncline, RollsWithoutSlipBelowCriticalAngle) {
  const double theta = 20.0 * M_PI / 180.0, mu = 0.4;  // tan(20 deg) = 0.36 < 7 mu / 2 = 1.4
  const auto [a, slip] = incline(theta, mu);
  // tolerance 1% (the DEM acceptance criterion): rigid rolling sphere a = 5/7 g sin(theta); the Mindlin
  // spring adds a tiny creep
  EXPECT_LT(report("incline rolling: a (m/s^2)", 5.0 / 7.0 * 9.81 * std::sin(theta), a, 0.01, "5/7 g sin"),
            0.01);
  EXPECT_NEAR(slip, 1.0, 1e-3) << "w r / v should be 1 when rolling without slip";
}

TEST(DemIncline, SlidesAboveCriticalAngle) {
  const double theta = 30.0 * M_PI / 180.0, mu = 0.1;  // tan(30 deg) = 0.58 > 7 mu / 2 = 0.35
  const auto [a, slip] = incline(theta, mu);
  const double expect = 9.81 * (std::sin(theta) - mu * std::cos(theta));
  // tolerance 1% (the DEM acceptance criterion): Coulomb sliding a = g (sin - mu cos)
  EXPECT_LT(report("incline sliding: a (m/s^2)", expect, a, 0.01, "g(sin - mu cos)"), 0.01);
  EXPECT_LT(slip, 0.9) << "a sliding grain spins slower than rolling";
}
