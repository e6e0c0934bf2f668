// Golden regression: three small collapses (about 500 grains with a size spread, the gate lifted at 1 m/s)
// whose final state is compared bit for bit with tests/solver/golden/data. A change that alters the physics
// the same way on every thread count fails here (the thread tests compare 1 thread with 2 and would pass).
//   walls_rolling    : side walls, two grain types (the per-pair constants path), rolling friction on
//   periodic_rolling : periodic slab in y, one grain type (the uniform constants path), rolling friction on
//   periodic_plain   : periodic slab, one grain type, no rolling friction, LIGGGHTS limitForce on
// Each runs on 1 and on 2 threads against the same reference (the engine is thread-count independent by
// design). References: tests/solver/golden/regenerate.sh.
#include <gtest/gtest.h>

#include <random>

#include "../golden/golden_state.hpp"
#include "dem_test_util.hpp"

using namespace grainflow::dem;

namespace {

struct GoldenCase {
  const char* name;
  bool periodic;
  bool two_types;
  double mu_r;
  bool limit_force;
};

constexpr GoldenCase kCases[] = {
    {"dem_walls_rolling", false, true, 0.05, false},
    {"dem_periodic_rolling", true, false, 0.05, false},
    {"dem_periodic_plain", true, false, 0.0, true},
};

// A jittered lattice of 10 x 5 x 10 grains (radii 0.35-0.45 mm, 0.94 mm apart, so none overlaps at the
// start), thrown towards the gate and downwards at random, behind a gate at x = 9.5 mm lifted at 1 m/s from
// t = 0; 10000 steps of 2 us (20 ms) in five run() calls (run boundaries, rebuilds and reorders included).
Engine golden_run(const GoldenCase& c, int threads) {
  EngineConfig cfg;
  cfg.dt = 2e-6;
  cfg.skin = 1.5e-4;
  cfg.threads = threads;
  cfg.reorder_every = 3;
  cfg.limit_normal_force = c.limit_force;
  const double a = 9.4e-4;
  cfg.tank = TankConfig{0.03, 5 * a, 0.02, c.periodic, true, true};  // periodic_y, end walls, floor
  cfg.gate = GateConfig{GateMode::lifting, 10 * a + 1e-5, 0.001, 1.0, 0.0};
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> jitter(-1.5e-5, 1.5e-5), radius(3.5e-4, 4.5e-4), speed(-0.05, 0.05);
  ParticleStore p;
  std::uint32_t id = 0;
  for (int k = 0; k < 10; ++k)
    for (int jy = 0; jy < 5; ++jy)
      for (int i = 0; i < 10; ++i) {
        const auto type = static_cast<std::uint16_t>(c.two_types ? (i + jy + k) % 2 : 0);
        const std::size_t s = p.add(
            id++, {a * (i + 0.5) + jitter(rng), a * (jy + 0.5) + jitter(rng), a * (k + 0.5) + jitter(rng)},
            radius(rng), type == 0 ? 2500.0 : 2600.0, type);
        p.set_velocity(s, {0.1 + speed(rng), speed(rng), -0.2 + speed(rng)});
        p.set_angular_velocity(s, {400.0 * speed(rng), 400.0 * speed(rng), 400.0 * speed(rng)});
      }
  MaterialSet mats;
  if (c.two_types) {
    const Material glass{"glass", 2500.0, 5e7, 0.45};
    const Material stiff{"stiff glass", 2600.0, 8e7, 0.3};
    mats.grains = {glass, stiff};
    mats.wall = Material{"steel", 7800.0, 2e8, 0.3};
    mats.grain_grain = {Interaction{0.9, 0.4, c.mu_r}, Interaction{0.7, 0.5, c.mu_r},
                        Interaction{0.7, 0.5, c.mu_r}, Interaction{0.5, 0.3, c.mu_r}};
    mats.grain_wall = {Interaction{0.8, 0.35, c.mu_r}, Interaction{0.6, 0.45, c.mu_r}};
  } else {
    mats = grainflow::dem::test::glass_set(0.9, 0.4, 0.35, c.mu_r);
  }
  Engine eng(cfg, mats, std::move(p));
  for (int chunk = 0; chunk < 5; ++chunk) eng.run(2000);
  return eng;
}

}  // namespace

TEST(DemGolden, FinalStatesMatchTheReferencesBitwiseOnOneAndTwoThreads) {
  for (const GoldenCase& c : kCases) {
    for (int threads : {1, 2}) {
      if (threads == 2 && grainflow::test::golden_write_mode())
        continue;  // the reference is the 1-thread run
      SCOPED_TRACE(std::string(c.name) + ", " + std::to_string(threads) + " thread(s)");
      const Engine e = golden_run(c, threads);
      // The case must exercise what it is for: contacts with histories, walls, a rebuild.
      ASSERT_GT(e.stats().rebuilds, 2u);
      std::size_t touching = 0;
      for (std::size_t k = 0; k < e.neighbors().entries(); ++k)
        touching += e.neighbors().history_empty(k) ? 0 : 1;
      std::printf("%s: %zu touching pairs, %llu rebuilds\n", c.name, touching,
                  static_cast<unsigned long long>(e.stats().rebuilds));
      ASSERT_GT(touching, 80u) << "the falling column should hold many contacts by the end";
      grainflow::test::GoldenRecord rec;
      grainflow::test::add_engine_state(rec, e);
      ASSERT_GT(rec.at("wall_ids").size(), 5u)
          << "grains should touch the floor and the walls (wall histories)";
      grainflow::test::expect_matches_golden(rec, c.name);
    }
  }
}
