// The grain measures on MPI ranks (parallel/rank_grain_reduction.hpp): each rank measures its share of a
// random deposit, the ranks' parts reduced; every rank must get bitwise the measures of all the grains on
// one process, for a split by index and a split along x (as the DEM's boxes hold them).
#include <mpi.h>

#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "../collapse/random_grains.hpp"
#include "grainflow/solver/collapse/grain_series.hpp"
#include "grainflow/solver/parallel/rank_grain_reduction.hpp"

namespace grainflow::parallel {
namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

std::vector<double> flat(const collapse::GrainSeries& m) {
  std::vector<double> v = {m.collapse.front_x,
                           m.collapse.furthest_grain_x,
                           m.collapse.max_height,
                           m.collapse.solid_volume,
                           m.collapse.phi_mean,
                           m.collapse.kinetic_energy,
                           m.collapse.max_speed,
                           m.collapse.moving_fraction,
                           m.deposit.connected_x,
                           m.deposit.x99,
                           m.deposit.x999,
                           m.bulk_speed,
                           m.collapse.potential_energy,
                           m.collapse.momentum[0],
                           m.collapse.momentum[1],
                           m.collapse.momentum[2]};
  v.insert(v.end(), m.profile.h.begin(), m.profile.h.end());
  v.insert(v.end(), m.deposit.thickness.begin(), m.deposit.thickness.end());
  return v;
}

TEST(RankGrainReduction, TheMeasuresOfEachRanksGrainsReducedAreBitwiseThoseOfAllGrainsOnOneProcess) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  constexpr double d = 0.0008, width = 0.01;
  const test::RandomGrains all = test::random_grains(8000, d, width, 5);
  const collapse::ProfileSettings s = test::random_grains_settings(d, width);
  const std::vector<double> whole = flat(collapse::measure_grains(all.state(), s));
  ASSERT_GT(whole[0], 0.04);  // a front

  const RankGrainReduction reduction(MPI_COMM_WORLD);
  const auto r = static_cast<std::size_t>(rank), n = static_cast<std::size_t>(size);
  const test::RandomGrains by_index = all.part([&](std::size_t i) { return i % n == r; });
  // Along x: rank r takes [r, r + 1) of `size` equal slabs of the wedge's 0.06 m (the last one what lies
  // beyond).
  const test::RandomGrains along_x = all.part([&](std::size_t i) {
    const auto slab = static_cast<std::size_t>(all.x[i] / (0.06 / static_cast<double>(size)));
    return std::min(slab, n - 1) == r;
  });
  for (const auto& [name, part] : {std::pair{"by index", &by_index}, std::pair{"along x", &along_x}}) {
    const std::vector<double> ranks = flat(collapse::measure_grains(part->state(), s, reduction));
    ASSERT_EQ(ranks.size(), whole.size()) << name;
    for (std::size_t i = 0; i < whole.size(); ++i)
      EXPECT_TRUE(same_bits(ranks[i], whole[i]))
          << name << ", value " << i << ": " << ranks[i] << " against " << whole[i];
  }
}

}  // namespace
}  // namespace grainflow::parallel
