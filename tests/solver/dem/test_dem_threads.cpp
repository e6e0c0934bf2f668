// Verification: the same collapse on 1 and 2 threads agrees (runout within 1e-6 m; by design the full state
// is bitwise identical), and two 2-thread runs are bitwise identical.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "dem_test_util.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

// A small jittered lattice column (1296 grains, l0 = 15.1 mm), gate released at t = 0, thrown towards +x at
// ~0.3 m/s under gravity: a dense, collisional, rebuilding run. Returns the engine after `steps`, taken as
// one run() unless `single_steps` (then step() after step()).
Engine column_run(int threads, int steps, bool single_steps = false, bool slices = false) {
  EngineConfig cfg;
  cfg.dt = 2e-6;
  cfg.skin = 2e-4;
  cfg.threads = threads;
  cfg.reorder_every = slices ? 1 : 5;  // on slices: every list built in cell order (as on ranks)
  cfg.chunks_on_cell_slices = slices;
  cfg.tank = TankConfig{0.06, 0.004, 0.05, true, true, true};
  cfg.gate = GateConfig{GateMode::instant, 0.0152, 0.002, 1.0, 0.0};
  ParticleStore p;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> j(-1.5e-5, 1.5e-5);
  std::uint32_t id = 0;
  const double a = 8.4e-4;
  for (int k = 0; k < 18; ++k)
    for (int jy = 0; jy < 4; ++jy)
      for (int i = 0; i < 18; ++i) {
        const std::size_t s =
            p.add(id++, {a * (i + 0.5) + j(rng), 0.001 * (jy + 0.5) + j(rng), a * (k + 0.5) + j(rng)}, 4e-4,
                  2500.0);
        p.set_velocity(s, {0.3 + 1e4 * j(rng), 1e4 * j(rng), 1e4 * j(rng)});
      }
  Engine eng(cfg, glass_set(0.9, 0.4, 0.4, 0.05), std::move(p));
  if (single_steps)
    for (int s = 0; s < steps; ++s) eng.step();
  else
    eng.run(static_cast<std::uint64_t>(steps));
  return eng;
}

double runout(const Engine& e) {
  const auto& x = e.particles().x;
  return *std::max_element(x.begin(), x.end());
}

bool bitwise_equal(const Engine& a, const Engine& b) {
  const ParticleStore& p = a.particles();
  const ParticleStore& q = b.particles();
  if (p.size() != q.size() || p.id != q.id) return false;
  for (const auto& [u, v] :
       {std::pair{&p.x, &q.x}, {&p.y, &q.y}, {&p.z, &q.z}, {&p.vx, &q.vx}, {&p.vz, &q.vz}, {&p.wy, &q.wy}})
    if (std::memcmp(u->data(), v->data(), u->size() * sizeof(double)) != 0) return false;
  return true;
}

}  // namespace

TEST(DemThreads, OneAndTwoThreadsAgreeAndTwoThreadRunsAreBitwiseIdentical) {
  const int steps = 3000;  // 6 ms: the front moves ~2 mm
  const Engine one = column_run(1, steps);
  const Engine two_a = column_run(2, steps);
  const Engine two_b = column_run(2, steps);
  const double r1 = runout(one), r2 = runout(two_a);
  std::printf(
      "runout after %d steps: 1 thread %.9f m, 2 threads %.9f m, |diff| %.3e m (tol 1e-6 m: the DEM "
      "acceptance criterion)\n",
      steps, r1, r2, std::fabs(r1 - r2));
  EXPECT_GT(r1, 0.0155) << "the front should have moved";
  EXPECT_LT(std::fabs(r1 - r2), 1e-6);
  EXPECT_TRUE(bitwise_equal(two_a, two_b)) << "two 2-thread runs differ";
  // Full neighbour list, per-particle sums in list order, only max/or reductions: thread-count independent.
  EXPECT_TRUE(bitwise_equal(one, two_a)) << "1 and 2 threads differ bitwise";
  EXPECT_GT(one.stats().rebuilds, 5u);
}

// run(N) kicks and drifts each chunk of grains inside the force loop of the step before (engine.cpp,
// "Velocity Verlet"); step() takes the separate passes. The state must be bitwise the same (same additions in
// the same order), here over several force-loop chunks, rebuilds and reorders, on 1 and 2 threads.
TEST(DemThreads, RunOfManyStepsIsBitwiseTheSameAsSingleSteps) {
  const int steps = 1500;
  for (int threads : {1, 2}) {
    const Engine whole = column_run(threads, steps);
    const Engine single = column_run(threads, steps, true);
    ASSERT_GT(whole.particles().size(), 3 * std::size_t{whole.neighbors().chunk_rows()})
        << "the column should span several force-loop chunks";
    EXPECT_GT(whole.stats().rebuilds, 2u);
    EXPECT_EQ(whole.stats().steps, single.stats().steps);
    EXPECT_EQ(whole.time(), single.time());
    EXPECT_TRUE(bitwise_equal(whole, single)) << threads << " thread(s): run(N) and N step() calls differ";
  }
}

// The force loop cut on the cell grid's x slices (a run on ranks; neighbor_list.hpp, chunks()): chunks of
// unequal sizes, the threads' runs cut at equal rows. 1 and 2 threads, and run(N) against N step() calls
// (the fused drift over uneven chunks), give the bitwise same state.
TEST(DemThreads, ChunksOnCellSlicesAreBitwiseTheSameOnAnyThreadCountAndInOneRun) {
  const int steps = 1500;
  const Engine one = column_run(1, steps, false, true);
  const Engine two = column_run(2, steps, false, true);
  const Engine two_single = column_run(2, steps, true, true);
  ASSERT_TRUE(one.neighbors().chunks_follow_slices());
  ASSERT_GT(one.neighbors().chunks(), 8U) << "the column should span many slices";
  EXPECT_GT(one.stats().rebuilds, 2u);
  EXPECT_TRUE(bitwise_equal(one, two)) << "1 and 2 threads differ bitwise on slices";
  EXPECT_TRUE(bitwise_equal(two, two_single)) << "run(N) and N step() calls differ on slices";
}

// A slab wide enough that the partner window is at least 1024 rows (the force loop's per-row partner
// prefetch is on: engine.cpp, kPrefetchWindow): 1 and 2 threads give the bitwise same state, as in the narrow
// column above. A lattice of 8 x 40 x 32 grains (d = 0.8 mm, 0.84 mm apart), jittered and thrown at random.
TEST(DemThreads, WideSlabWithThePartnerPrefetchIsBitwiseTheSameOnOneAndTwoThreads) {
  auto wide_run = [](int threads) {
    EngineConfig cfg;
    cfg.dt = 2e-6;
    cfg.skin = 2e-4;
    cfg.threads = threads;
    cfg.reorder_every = 2;
    const double a = 8.4e-4;
    cfg.tank = TankConfig{0.02, 40 * a, 0.04, true, true, true};
    cfg.gate.mode = GateMode::absent;
    ParticleStore p;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> j(-1.5e-5, 1.5e-5);
    std::uint32_t id = 0;
    for (int i = 0; i < 8; ++i)
      for (int k = 0; k < 32; ++k)
        for (int jy = 0; jy < 40; ++jy) {
          const std::size_t s =
              p.add(id++, {0.002 + a * (i + 0.5) + j(rng), a * (jy + 0.5) + j(rng), a * (k + 0.5) + j(rng)},
                    4e-4, 2500.0);
          p.set_velocity(s, {2e4 * j(rng), 2e4 * j(rng), 2e4 * j(rng)});
        }
    Engine eng(cfg, glass_set(0.9, 0.4, 0.4), std::move(p));
    eng.run(200);
    return eng;
  };
  const Engine one = wide_run(1);
  const Engine two = wide_run(2);
  std::printf("wide slab: %zu grains, partner window %u rows, %llu rebuilds\n", one.particles().size(),
              one.neighbors().chunk_rows(), static_cast<unsigned long long>(one.stats().rebuilds));
  ASSERT_GE(one.neighbors().chunk_rows(), 1024u) << "the slab no longer reaches the prefetch's window";
  EXPECT_GT(one.stats().rebuilds, 1u);
  EXPECT_TRUE(bitwise_equal(one, two)) << "1 and 2 threads differ bitwise on the wide slab";
}
