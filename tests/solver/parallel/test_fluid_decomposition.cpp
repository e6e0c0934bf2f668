// Ghost filling through MpiFluidDecomposition on 1–4 ranks: after fill_cell_ghosts(f, dec) and
// fill_velocity_ghosts(u, dec) every entry of a box's padded field (ghosts, edges and corners included)
// equals the undecomposed field's after fill_cell_ghosts(f, bc) / fill_velocity_ghosts(u, bc), bitwise. Walls
// with a moving lid velocity, an open top, periodic or walled y; cuts along x, y and 2 × 2. And the explicit
// momentum operators (momentum.hpp) on the box against the whole grid's, on every unknown face.
#include <gtest/gtest.h>
#include <mpi.h>

#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/decomposition.hpp"
#include "grainflow/solver/fluid/momentum.hpp"
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"
#include "parallel_test_util.hpp"

namespace fluid = grainflow::fluid;
using grainflow::parallel::CartesianDecomposition;
using grainflow::parallel::MpiFluidDecomposition;
using grainflow::parallel::RankGrid;

namespace {

// A value unique to each interior entry (ghosts are left at a sentinel for the fill to overwrite).
void fill_pattern(fluid::Array3& a, double seed) {
  a.fill(-7.0);
  for (int k = 0; k < a.nz(); ++k)
    for (int j = 0; j < a.ny(); ++j)
      for (int i = 0; i < a.nx(); ++i)
        a(i, j, k) = std::sin(seed + 0.37 * i + 1.13 * j + 2.71 * k) + 0.01 * i * j;
}

// Counts the entries of the box's padded range that differ from the global field at (lo + i, lo + j, k).
long mismatches(const fluid::Array3& local, const fluid::Array3& global, const CartesianDecomposition& dec) {
  long bad = 0;
  const int g = local.ghost();
  auto range = [&](int d) {
    return local.stride(d) == 0 ? std::array<int, 2>{0, 1} : std::array<int, 2>{-g, local.n(d) + g};
  };
  const auto rx = range(0), ry = range(1), rz = range(2);
  for (int k = rz[0]; k < rz[1]; ++k)
    for (int j = ry[0]; j < ry[1]; ++j)
      for (int i = rx[0]; i < rx[1]; ++i)
        if (local(i, j, k) != global(dec.lo()[0] + i, dec.lo()[1] + j, k)) ++bad;
  return bad;
}

void check(bool periodic_y, RankGrid rg) {
  fluid::Grid grid = fluid::Grid::box({12, 12, 6}, {1.2, 0.8, 0.6});
  fluid::Boundaries bc = fluid::Boundaries::closed_box();
  bc.at(0, 1).wall_velocity = {0.0, 0.3, -0.2};
  bc.at(2, 1).kind = fluid::BcKind::kOpen;
  bc.at(2, 0).wall_velocity = {0.5, 0.25, 0.0};
  if (periodic_y) bc.at(1, 0).kind = bc.at(1, 1).kind = fluid::BcKind::kPeriodic;
  const CartesianDecomposition cart(MPI_COMM_WORLD, grid.n, {false, periodic_y, false}, rg);
  MpiFluidDecomposition dec(cart, grid, bc);

  fluid::Array3 cg = fluid::make_cell_field(grid);
  fluid::FaceVector ug = fluid::make_face_vector(grid);
  fill_pattern(cg, 0.1);
  for (int c = 0; c < 3; ++c) fill_pattern(ug.comp[static_cast<std::size_t>(c)], 1.0 + c);
  fluid::Array3 cl = fluid::make_cell_field(dec.grid());
  fluid::FaceVector ul = fluid::make_face_vector(dec.grid());
  auto copy_box = [&](const fluid::Array3& from, fluid::Array3& to) {
    for (int k = 0; k < to.nz(); ++k)
      for (int j = 0; j < to.ny(); ++j)
        for (int i = 0; i < to.nx(); ++i) to(i, j, k) = from(cart.lo()[0] + i, cart.lo()[1] + j, k);
  };
  copy_box(cg, cl);
  fluid::fill_cell_ghosts(cg, bc);
  fluid::fill_velocity_ghosts(ug, bc);
  // The box's faces 0..n after the undecomposed fill: there a periodic direction's face N is face 0 and a
  // wall face is 0, as the box's last face must be.
  for (std::size_t c = 0; c < 3; ++c) copy_box(ug.comp[c], ul.comp[c]);
  fluid::fill_cell_ghosts(cl, dec);
  fluid::fill_velocity_ghosts(ul, dec);
  EXPECT_EQ(mismatches(cl, cg, cart), 0) << "cell field";
  for (std::size_t c = 0; c < 3; ++c)
    EXPECT_EQ(mismatches(ul.comp[c], ug.comp[c], cart), 0) << "component " << c;
}

// The explicit momentum operators (advection, viscous stress and its diagonal) on the box's unknown faces,
// both faces on a cut included, from ghosts filled through the decomposition, against the whole grid's
// (across a periodic y, the box's face N is the whole grid's face 0).
void check_momentum(bool periodic_y, RankGrid rg) {
  fluid::Grid grid = fluid::Grid::box({12, 12, 6}, {1.2, 0.8, 0.6});
  fluid::Boundaries bc = fluid::Boundaries::closed_box();
  bc.at(0, 1).wall_velocity = {0.0, 0.3, -0.2};
  bc.at(2, 1).kind = fluid::BcKind::kOpen;
  if (periodic_y) bc.at(1, 0).kind = bc.at(1, 1).kind = fluid::BcKind::kPeriodic;
  const CartesianDecomposition cart(MPI_COMM_WORLD, grid.n, {false, periodic_y, false}, rg);
  MpiFluidDecomposition dec(cart, grid, bc);
  fluid::FaceVector ug = fluid::make_face_vector(grid), ul = fluid::make_face_vector(dec.grid());
  fluid::Array3 amg = fluid::make_cell_field(grid), aml = fluid::make_cell_field(dec.grid());
  for (int c = 0; c < 3; ++c) fill_pattern(ug.comp[static_cast<std::size_t>(c)], 1.0 + c);
  fill_pattern(amg, 5.0);
  fluid::fill_velocity_ghosts(ug, bc);
  fluid::fill_cell_ghosts(amg, bc);
  auto copy_box = [&](const fluid::Array3& from, fluid::Array3& to) {
    for (int k = 0; k < to.nz(); ++k)
      for (int j = 0; j < to.ny(); ++j)
        for (int i = 0; i < to.nx(); ++i) to(i, j, k) = from(cart.lo()[0] + i, cart.lo()[1] + j, k);
  };
  for (std::size_t c = 0; c < 3; ++c) copy_box(ug.comp[c], ul.comp[c]);
  copy_box(amg, aml);
  fluid::fill_velocity_ghosts(ul, dec);
  fluid::fill_cell_ghosts(aml, dec);
  fluid::FaceVector advg = fluid::make_face_vector(grid), visg = advg, dgg = advg;
  fluid::FaceVector advl = fluid::make_face_vector(dec.grid()), visl = advl, dgl = advl;
  fluid::advection(grid, bc, ug, advg);
  fluid::viscous(grid, bc, ug, amg, visg, dgg);
  fluid::advection(dec.grid(), dec.boundaries(), ul, advl);
  fluid::viscous(dec.grid(), dec.boundaries(), ul, aml, visl, dgl);
  long bad = 0, faces = 0;
  for (int c = 0; c < 3; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    for (int k = 0; k < dec.grid().n[2] + (c == 2); ++k)
      for (int j = 0; j < dec.grid().n[1] + (c == 1); ++j)
        for (int i = 0; i < dec.grid().n[0] + (c == 0); ++i) {
          const int d = c, n = dec.grid().n[static_cast<std::size_t>(c)];
          const int id = c == 0 ? i : (c == 1 ? j : k);
          if (!fluid::face_is_unknown(d, id, n, dec.boundaries())) continue;
          int gj = cart.lo()[1] + j;
          if (periodic_y) gj %= grid.n[1];
          const int gi = cart.lo()[0] + i;
          ++faces;
          if (advl.comp[cu](i, j, k) != advg.comp[cu](gi, gj, k) ||
              visl.comp[cu](i, j, k) != visg.comp[cu](gi, gj, k) ||
              dgl.comp[cu](i, j, k) != dgg.comp[cu](gi, gj, k))
            ++bad;
        }
  }
  EXPECT_GT(faces, 0);
  EXPECT_EQ(bad, 0) << "of " << faces << " faces";
}

using grainflow::parallel::testing::world_size;

}  // namespace

TEST(FluidDecompositionGhosts, CutAlongXMatchesTheUndecomposedFill) {
  check(false, RankGrid{world_size(), 1});
  check(true, RankGrid{world_size(), 1});
}

TEST(FluidDecompositionGhosts, BoxesNarrowerThanThreeCellsAreRefused) {
  if (world_size() < 2) GTEST_SKIP() << "needs a cut";
  const fluid::Grid grid = fluid::Grid::box({2 * world_size(), 4, 4}, {1, 1, 1});
  const CartesianDecomposition cart(MPI_COMM_WORLD, grid.n, {false, false, false}, RankGrid{world_size(), 1});
  EXPECT_THROW(MpiFluidDecomposition(cart, grid, fluid::Boundaries::closed_box()), std::invalid_argument);
}

TEST(FluidDecompositionGhosts, CutAlongYMatchesTheUndecomposedFill) {
  check(false, RankGrid{1, world_size()});
  check(true, RankGrid{1, world_size()});
}

TEST(FluidDecompositionGhosts, TwoByTwoMatchesTheUndecomposedFill) {
  if (world_size() != 4) GTEST_SKIP() << "2 x 2 needs 4 ranks";
  check(false, RankGrid{2, 2});
  check(true, RankGrid{2, 2});
}

TEST(FluidDecompositionMomentum, OperatorsOnTheBoxesMatchTheUndecomposedOnes) {
  for (const bool periodic_y : {false, true}) {
    check_momentum(periodic_y, RankGrid{world_size(), 1});
    check_momentum(periodic_y, RankGrid{1, world_size()});
    if (world_size() == 4) check_momentum(periodic_y, RankGrid{2, 2});
  }
}

// Boxes of given cell planes (a coupled run's load balance): each rank owns the cells between its planes, the
// neighbours are those of the rank grid the planes make, and planes that do not run from 0 to the cell count
// or do not match the rank count are refused.
TEST(FluidDecompositionSplits, GivenCellPlanesMakeUnevenBoxes) {
  const int ranks = world_size();
  std::array<std::vector<int>, 2> splits{std::vector<int>{}, std::vector<int>{0, 5}};
  for (int r = 0; r < ranks; ++r) splits[0].push_back(3 * r);
  splits[0].push_back(3 * ranks + 7);  // the last box 10 cells, the others 3
  const CartesianDecomposition cart(MPI_COMM_WORLD, {3 * ranks + 7, 5, 4}, {false, false, false}, splits);
  EXPECT_EQ(cart.rank_grid().px, ranks);
  EXPECT_EQ(cart.rank_grid().py, 1);
  const int r = cart.coords()[0];
  EXPECT_EQ(cart.lo()[0], 3 * r);
  EXPECT_EQ(cart.hi()[0], r + 1 < ranks ? 3 * r + 3 : 3 * ranks + 7);
  EXPECT_EQ(cart.local_cells()[1], 5);
  EXPECT_EQ(cart.splits(0), splits[0]);
  std::array<std::vector<int>, 2> bad = splits;
  bad[0].back() += 1;  // past the grid
  EXPECT_THROW(CartesianDecomposition(MPI_COMM_WORLD, {3 * ranks + 7, 5, 4}, {false, false, false}, bad),
               std::invalid_argument);
  bad = splits;
  bad[1] = {0, 2, 5};  // two boxes along y: px py = 2 ranks
  if (ranks != 2) {
    EXPECT_THROW(CartesianDecomposition(MPI_COMM_WORLD, {3 * ranks + 7, 5, 4}, {false, false, false}, bad),
                 std::invalid_argument);
  }
}
