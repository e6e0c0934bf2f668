// Verification of the linear spring-dashpot normal part (LIGGGHTS `model hooke`, hooke_normal.hpp) against
// the damped harmonic oscillator it is: a head-on impact of two spheres, or of one sphere on the floor, with
// the reduced mass m* and stiffness kn of the pair,
//   m* d'' + gamma_n d' + kn d = 0,   contact time t_c = pi / omega_d,  omega_d = sqrt(kn/m* -
//   (gamma_n/2m*)^2), rebound ratio exp(-gamma_n t_c / 2m*) = e (gamma_n = -2 beta sqrt(m* kn), beta from e),
// whatever the impact speed (the stiffness is sized once, from the characteristic velocity v_c).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem_test_util.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

constexpr double kR = 4e-4;  // grain radius (m)
constexpr double kVc = 0.5;  // characteristic velocity of the stiffness (m/s)
constexpr int kStepsPerContact = 2000;

struct Oscillator {
  double m_eff, kn, gamma;
  double contact_time() const {
    const double wd = std::sqrt(kn / m_eff - (gamma / (2.0 * m_eff)) * (gamma / (2.0 * m_eff)));
    return std::numbers::pi / wd;
  }
  double rebound() const { return std::exp(-gamma / (2.0 * m_eff) * contact_time()); }
};

// kn and gamma_n written out from LIGGGHTS src/normal_model_hooke.h (not from the code under test).
Oscillator oscillator(bool wall, double e) {
  const Material g = glass();
  const double m = 2500.0 * 4.0 / 3.0 * std::numbers::pi * kR * kR * kR;
  const double m_eff = wall ? m : 0.5 * m;
  const double r_eff = wall ? kR : 0.5 * kR;
  const double y_eff = 1.0 / (2.0 * (1.0 - g.poisson_ratio * g.poisson_ratio) / g.youngs_modulus);
  const double kn = 16.0 / 15.0 * std::sqrt(r_eff) * y_eff *
                    std::pow(15.0 * m_eff * kVc * kVc / (16.0 * std::sqrt(r_eff) * y_eff), 0.2);
  const double le = std::log(e);
  const double gamma =
      e < 1.0 ? std::sqrt(4.0 * m_eff * kn / (1.0 + (std::numbers::pi / le) * (std::numbers::pi / le))) : 0.0;
  return {m_eff, kn, gamma};
}

struct Impact {
  double duration = 0.0, rebound = 0.0;
};

// Two grains approaching at +-v/2 (or one onto the floor at v), no gravity, dt = t_c / kStepsPerContact.
Impact impact(bool wall, double e, double v) {
  const Oscillator osc = oscillator(wall, e);
  const double dt = osc.contact_time() / kStepsPerContact;
  EngineConfig cfg = free_space(dt);
  ParticleStore p;
  const double gap = 0.05 * kR;
  if (wall) {
    p.add(0, {0.025, 0.025, kR + gap}, kR, 2500.0);
    p.set_velocity(0, {0.0, 0.0, -v});
  } else {
    p.add(0, {0.025 - kR - 0.5 * gap, 0.025, 0.025}, kR, 2500.0);
    p.add(1, {0.025 + kR + 0.5 * gap, 0.025, 0.025}, kR, 2500.0);
    p.set_velocity(0, {0.5 * v, 0.0, 0.0});
    p.set_velocity(1, {-0.5 * v, 0.0, 0.0});
  }
  MaterialSet mats = glass_set(e, 0.0, 0.0);
  mats.normal_model = NormalModel::hooke;
  mats.characteristic_velocity = kVc;
  Engine eng(cfg, mats, std::move(p));
  Impact res;
  std::size_t contact_steps = 0;
  bool started = false;
  for (int s = 0; s < 20 * kStepsPerContact; ++s) {
    eng.step();
    const ParticleStore& q = eng.particles();
    const double overlap = wall ? kR - q.z[0] : 2 * kR - std::fabs(q.x[q.slot_of(1)] - q.x[q.slot_of(0)]);
    if (overlap > 0.0) {
      started = true;
      ++contact_steps;
    } else if (started) {
      break;
    }
  }
  const ParticleStore& q = eng.particles();
  const double vout = wall ? q.vz[0] : q.vx[q.slot_of(1)] - q.vx[q.slot_of(0)];
  res.duration = static_cast<double>(contact_steps) * dt;
  res.rebound = std::fabs(vout) / v;
  return res;
}

}  // namespace

struct HookeCase {
  bool wall;
  double e;
};

class HookeImpact : public ::testing::TestWithParam<HookeCase> {};

// Tolerances: the contact is counted in whole steps (1 step = 1/2000 of t_c: 5e-4) and velocity Verlet
// evaluates the dashpot at the half-step velocity, an O(dt) error in the dissipated energy; 0.5 % covers both
// with a margin (measured: at most 1.0e-3, e = 0.3 on the wall).
TEST_P(HookeImpact, ContactTimeAndRestitutionAreThoseOfTheDampedOscillatorAtAnySpeed) {
  const HookeCase c = GetParam();
  const Oscillator osc = oscillator(c.wall, c.e);
  const std::string tag = std::string(c.wall ? "hooke sphere-wall" : "hooke sphere-sphere") +
                          " e=" + std::to_string(c.e).substr(0, 4);
  EXPECT_NEAR(osc.rebound(), c.e, 1e-12) << "the oscillator's own rebound is e (gamma from beta)";
  for (double v : {0.05, 0.5, 2.0}) {  // a linear spring: t_c and e do not depend on the impact speed
    const Impact r = impact(c.wall, c.e, v);
    const std::string at = tag + " v=" + std::to_string(v).substr(0, 4);
    EXPECT_LT(report(at + " contact time (s)", osc.contact_time(), r.duration, 5e-3, "damped oscillator"),
              5e-3);
    EXPECT_LT(report(at + " rebound ratio", c.e, r.rebound, 5e-3, "restitution e"), 5e-3);
  }
}

INSTANTIATE_TEST_SUITE_P(Dem, HookeImpact,
                         ::testing::Values(HookeCase{false, 1.0}, HookeCase{false, 0.9},
                                           HookeCase{false, 0.5}, HookeCase{true, 0.9}, HookeCase{true, 0.3}),
                         [](const auto& info) {
                           return std::string(info.param.wall ? "SphereWall" : "SphereSphere") + "_e" +
                                  std::to_string(static_cast<int>(std::lround(100 * info.param.e)));
                         });

// The stiffness is sized so that an impact at v_c overlaps as Hertz's contact would (LIGGGHTS' choice):
// with Hertz's peak overlap d_H = (15 m* v_c^2 / (16 Y* sqrt(R*)))^(2/5) (Hertz 1882), kn = 16/15 Y* sqrt(R*)
// d_H^(1/2), and the linear spring's peak overlap sqrt(m* v_c^2 / kn) = d_H exactly. The code's kn and kt are
// checked against that, for the wall pair (R* = r, m* = m).
TEST(HookeNormal, StiffnessMatchesHertzPeakOverlapAtTheCharacteristicVelocity) {
  const Oscillator osc = oscillator(true, 1.0);
  const Material g = glass();
  const double y_eff = 1.0 / (2.0 * (1.0 - g.poisson_ratio * g.poisson_ratio) / g.youngs_modulus);
  const double d_hertz = std::pow(15.0 * osc.m_eff * kVc * kVc / (16.0 * y_eff * std::sqrt(kR)), 0.4);
  MaterialSet mats = glass_set(1.0, 0.0, 0.0);
  mats.normal_model = NormalModel::hooke;
  mats.characteristic_velocity = kVc;
  const PairConstants& pc = PairTable(mats).wall(0);
  ContactGeometry geo{};
  geo.reff = kR;
  geo.meff = osc.m_eff;
  for (double dn : {1e-8, 1e-6, 1e-5}) {  // independent of the overlap
    geo.deltan = dn;
    const ContactStiffness k = HookeNormal::stiffness(pc.law.data(), geo);
    EXPECT_NEAR(k.kn / (16.0 / 15.0 * y_eff * std::sqrt(kR) * std::sqrt(d_hertz)), 1.0, 1e-12);
    EXPECT_EQ(k.kt, k.kn);  // LIGGGHTS hooke: kt = kn
    EXPECT_NEAR(kVc * std::sqrt(osc.m_eff / k.kn) / d_hertz, 1.0, 1e-12);
    EXPECT_EQ(k.gamman, 0.0);  // e = 1: no dashpot
  }
}
