// (slow label) The DEM on 4 ranks through a whole D1-like column collapse (a = h0/l0 = 0.5, ~1800 grains of
// 0.8 mm +- 10 %, periodic slab, the gate lifted at 1 m/s, to T = t / sqrt(h0 / g) = 8 in an 80 mm tank):
// the imbalance of the ranks' work with the cuts re-placed at every migration, against the goal of a
// distributed run (max / mean <= 1.15 throughout), and the deposit against the same run on one rank. The
// ranks' engines cut their force loops on the cell grid's slices (docs/parallel.md, "Determinism"), so every
// grain is bitwise the one-rank run's at the end, 85 000 steps into a chaotic flow: the spread that rounding
// alone makes is printed beside it (a one-rank run whose start differs by 1e-12 m in one grain's position).
// Oversubscribed runs give the work counts, not the times.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "grainflow/solver/dem/packing.hpp"
#include "grainflow/solver/parallel/distributed_dem.hpp"
#include "parallel_test_util.hpp"

using namespace grainflow;

namespace {

dem::PackingConfig column() {
  dem::PackingConfig pc;
  pc.column_length = 0.02;
  pc.column_height = 0.01;
  pc.width = 0.004;
  pc.diameter = 8e-4;
  pc.size_spread = 0.1;
  pc.grain = dem::Material{"glass", 2500.0, 5e7, 0.45};
  pc.wall = pc.grain;
  pc.grain_grain = dem::Interaction{0.9, 0.4, 0.0};
  pc.grain_wall = dem::Interaction{0.9, 0.4, 0.0};
  pc.threads = 1;
  return pc;
}

// The deposit's front: the x below which 99 % of the grains lie, and its height: the z below which 99 % lie.
struct Deposit {
  double x99 = 0.0, z99 = 0.0;
};

Deposit deposit(const dem::ParticleStore& p) {
  std::vector<double> x = p.x, z = p.z;
  const auto k = static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(x.size()));
  std::nth_element(x.begin(), x.begin() + k, x.end());
  std::nth_element(z.begin(), z.begin() + k, z.end());
  return {x[static_cast<std::size_t>(k)], z[static_cast<std::size_t>(k)]};
}

}  // namespace

TEST(DistributedDemSlow, ImbalanceThroughAColumnCollapseOnFourRanks) {
  if (parallel::testing::world_size() != 4) GTEST_SKIP() << "runs on 4 ranks";
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const dem::PackingConfig pc = column();
  dem::ParticleStore grains;
  if (rank == 0) {
    const dem::PackingResult packed = dem::pack_column(pc);
    ASSERT_TRUE(packed.settled);
    grains = packed.particles;
  }
  dem::EngineConfig e = dem::packing_engine_config(pc);
  e.tank.length = 0.08;
  e.threads = 1;
  e.gate = dem::GateConfig{dem::GateMode::lifting, pc.column_length, pc.gate_thickness, 1.0, 0.0};
  const dem::MaterialSet mats = dem::packing_materials(pc, false);
  const double time_scale = std::sqrt(pc.column_height / 9.81);
  const auto steps = static_cast<std::uint64_t>(8.0 * time_scale / e.dt);
  // One rank, and one rank from a start perturbed by 1e-12 m: the spread rounding alone makes.
  Deposit one, perturbed;
  dem::ParticleStore one_grains;
  if (rank == 0) {
    parallel::DistributedDem a(MPI_COMM_SELF, e, mats, grains);
    a.run(steps);
    one_grains = a.gather_grains();
    one = deposit(one_grains);
    dem::ParticleStore shifted = grains;
    shifted.x[0] += 1e-12;
    parallel::DistributedDem b(MPI_COMM_SELF, e, mats, shifted);
    b.run(steps);
    perturbed = deposit(b.gather_grains());
    std::printf("1 rank: front x99 %.3f mm, height z99 %.3f mm; perturbed start: %.3f mm, %.3f mm\n",
                1e3 * one.x99, 1e3 * one.z99, 1e3 * perturbed.x99, 1e3 * perturbed.z99);
  }
  for (const auto grid : {parallel::RankGrid{4, 1}, parallel::RankGrid{2, 2}}) {
    parallel::DistributedDemOptions opt;
    opt.px = grid.px;
    opt.py = grid.py;
    // The 4 mm slab holds two boxes of one ghost width (1.08 mm) across.
    parallel::DistributedDem run(MPI_COMM_WORLD, e, mats, grains, opt);
    run.run(steps);
    const dem::ParticleStore many = run.gather_grains();
    if (rank == 0) {
      const Deposit d = deposit(many);
      std::printf(
          "%d x %d ranks, %zu grains, %llu steps: %llu migrations, worst imbalance %.3f at T = %.2f, "
          "last %.3f; front x99 %.3f mm, height z99 %.3f mm\n",
          run.px(), run.py(), many.size(), static_cast<unsigned long long>(steps),
          static_cast<unsigned long long>(run.stats().migrations), run.stats().worst_imbalance,
          run.stats().worst_imbalance_time / time_scale, run.stats().imbalance, 1e3 * d.x99, 1e3 * d.z99);
      EXPECT_LE(run.stats().worst_imbalance, 1.15) << grid.px << " x " << grid.py;
      std::size_t differ = 0;
      for (std::size_t i = 0; i < many.size(); ++i)
        differ += many.x[i] != one_grains.x[i] || many.z[i] != one_grains.z[i] ||
                          many.vx[i] != one_grains.vx[i] || many.fz[i] != one_grains.fz[i] ||
                          many.wy[i] != one_grains.wy[i]
                      ? 1
                      : 0;
      std::printf("%zu of %zu grains differ from the one-rank run\n", differ, many.size());
      EXPECT_EQ(differ, 0U) << grid.px << " x " << grid.py;
    }
    MPI_Barrier(MPI_COMM_WORLD);
  }
}
