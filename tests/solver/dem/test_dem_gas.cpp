// Verification: frictionless elastic gas (no gravity, no walls: periodic y, open x/z) conserves energy
// (kinetic + Hertz elastic) and momentum.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem_test_util.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

constexpr double kR = 4e-4;

// Hertz elastic energy U = 8/15 Y* sqrt(R*) dn^(5/2) per touching pair (integral of 4/3 Y* sqrt(R*)
// dn^(3/2)).
double elastic_energy(const Engine& eng, const PairTable& t) {
  const ParticleStore& p = eng.particles();
  const double w = eng.config().tank.width;
  double u = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p.x[i] - p.x[j], dy = minimum_image(p.y[i] - p.y[j], w), dz = p.z[i] - p.z[j];
      const double dn = p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (dn > 0.0) {
        const double reff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
        u += 8.0 / 15.0 * t.grain(0, 0).y_eff * std::sqrt(reff) * std::pow(dn, 2.5);
      }
    }
  return u;
}

}  // namespace

TEST(DemGas, EnergyAndMomentumConserved) {
  EngineConfig cfg = free_space(5e-7, 0.05);
  cfg.tank.periodic_y = true;
  cfg.tank.width = 0.006;
  cfg.tank.floor = false;
  cfg.tank.end_walls = false;
  const MaterialSet set = glass_set(1.0, 0.0, 0.0);
  ParticleStore p;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::uint32_t id = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) {
        const std::size_t s =
            p.add(id++, {0.022 + 1.2e-3 * i, 0.0006 + 1.2e-3 * j, 0.022 + 1.2e-3 * k}, kR, 2500.0);
        p.set_velocity(s, {u(rng), u(rng), u(rng)});
        p.set_angular_velocity(s, {100 * u(rng), 100 * u(rng), 100 * u(rng)});
      }
  Engine eng(cfg, set, std::move(p));
  const PairTable table(set);
  const double e0 = eng.kinetic_energy() + elastic_energy(eng, table);
  const Vec3 p0 = eng.momentum();
  double scale = 0.0;  // sum m |v|: the momentum tolerance is relative to it
  for (std::size_t i = 0; i < eng.particles().size(); ++i)
    scale += eng.particles().mass[i] * norm(eng.particles().velocity(i));
  eng.run(100000);
  const double e1 = eng.kinetic_energy() + elastic_energy(eng, table);
  const Vec3 p1 = eng.momentum();
  std::printf("gas: %llu rebuilds, max overlap %.3f%% of d\n",
              static_cast<unsigned long long>(eng.stats().rebuilds), 100 * eng.stats().max_overlap_ratio);
  // tolerance 1e-3 over 1e5 steps (velocity Verlet is symplectic: bounded energy error)
  EXPECT_LT(report("gas energy after 1e5 steps (J)", e0, e1, 1e-3, "symplectic Verlet"), 1e-3);
  const double dp = norm(p1 - p0) / scale;
  std::printf("gas momentum change |dP| / sum m|v| = %.3e (tol 1e-12: round-off)\n", dp);
  EXPECT_LT(dp, 1e-12);
}
