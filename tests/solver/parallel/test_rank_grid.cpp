// The rank grid choice and the even split of cells (pure functions; run on every rank count like the rest).
#include <gtest/gtest.h>

#include <stdexcept>

#include "grainflow/solver/parallel/rank_grid.hpp"

using grainflow::parallel::checked_rank_grid;
using grainflow::parallel::choose_rank_grid;
using grainflow::parallel::owned_range;
using grainflow::parallel::RankGrid;

TEST(RankGrid, LeastCutArea) {
  // 120 x 40 x 60 (the full-width tank at 2.5 mm): cutting x costs 40·60 per cut, y 120·60.
  EXPECT_EQ(choose_rank_grid(4, {120, 40, 60}).px, 4);
  // A square footprint: 2 x 2 cuts 2·(64·8) cells, 4 x 1 cuts 3·(64·8).
  const RankGrid g = choose_rank_grid(4, {64, 64, 8});
  EXPECT_EQ(g.px, 2);
  EXPECT_EQ(g.py, 2);
  // 16 ranks on 120 x 40: 8 x 2 cuts 7·40 + 1·120 = 400 (× nz), 16 x 1: 600, 4 x 4: 3·40 + 3·120 = 480.
  const RankGrid h = choose_rank_grid(16, {120, 40, 60});
  EXPECT_EQ(h.px, 8);
  EXPECT_EQ(h.py, 2);
  // The slab (one cell across) is cut along x only; a prime count too.
  EXPECT_EQ(choose_rank_grid(3, {48, 1, 24}).px, 3);
  EXPECT_EQ(choose_rank_grid(7, {48, 1, 24}).py, 1);
}

TEST(RankGrid, TooManyRanksOrAWrongRequestThrow) {
  EXPECT_THROW(choose_rank_grid(5, {4, 1, 8}), std::invalid_argument);
  EXPECT_THROW(checked_rank_grid({2, 2}, 3, {10, 10, 1}), std::invalid_argument);
  EXPECT_THROW(checked_rank_grid({1, 2}, 2, {10, 1, 1}), std::invalid_argument);
  EXPECT_EQ(checked_rank_grid({1, 2}, 2, {10, 4, 1}).py, 2);
  // With a least box width (the fluid's 3 cells along a cut): 2 boxes across 5 cells leave one of 2.
  EXPECT_THROW(checked_rank_grid({1, 2}, 2, {10, 5, 1}, 3), std::invalid_argument);
  EXPECT_EQ(checked_rank_grid({1, 2}, 2, {10, 6, 1}, 3).py, 2);
  EXPECT_EQ(checked_rank_grid({2, 1}, 2, {6, 1, 1}, 3).px, 2);  // an uncut direction needs no width
}

TEST(RankGrid, EvenSplitCoversTheGrid) {
  for (int n : {1, 7, 13, 120})
    for (int p = 1; p <= std::min(n, 9); ++p) {
      int next = 0;
      for (int r = 0; r < p; ++r) {
        const auto c = owned_range(n, p, r);
        EXPECT_EQ(c.lo, next);
        EXPECT_GE(c.size(), n / p);
        EXPECT_LE(c.size(), (n + p - 1) / p);
        next = c.hi;
      }
      EXPECT_EQ(next, n);
    }
}
