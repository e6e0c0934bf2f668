// Halo exchange on 1–4 ranks: after the exchange every entry within the exchanged layers along x and y holds
// the value of the rank that owns it (the face on a cut: the box above it; across a periodic direction the
// wrapped entry's owner), ghosts at a wall and beyond the layers are untouched. For cell fields and each face
// component, 1 and 2 layers.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdlib>
#include <optional>

#include "grainflow/solver/parallel/halo_exchange.hpp"
#include "parallel_test_util.hpp"

using grainflow::fluid::Array3;
using grainflow::parallel::CartesianDecomposition;
using grainflow::parallel::HaloExchange;
using grainflow::parallel::RankGrid;

namespace {

constexpr double kUntouched = -1.0;  // what a ghost holds before the exchange

// extra[d] = 1 for the faces normal to d. The global index along d of a local index, wrapped across a
// periodic direction (n_d cells there, the face n_d being face 0), or nothing outside a wall.
std::optional<int> global_index(const CartesianDecomposition& dec, int d, int local, int extra) {
  const auto du = static_cast<std::size_t>(d);
  const int N = dec.global_cells()[du];
  int g = dec.lo()[du] + local;
  if (dec.periodic()[du]) return ((g % N) + N) % N;
  if (g < 0 || g >= N + extra) return std::nullopt;
  return g;
}

// A value unique to each global entry, plus a fraction naming the rank that owns it (exact in binary), so
// that a ghost must come from the owner: for a face on a cut, the box above it.
double value_at(int gi, int gj, int k, int owner) {
  return 1.0 + gi + 1000.0 * gj + 1.0e6 * (k + 3) + 0.125 * (owner + 1);
}

// The rank coordinate along d owning global index g (wrapped): the box with lo <= g < hi; the face on the
// high wall (g = N) is the last box's.
int owner_coord(const CartesianDecomposition& dec, int d, int g) {
  const auto du = static_cast<std::size_t>(d);
  const int N = dec.global_cells()[du], p = d == 0 ? dec.rank_grid().px : dec.rank_grid().py;
  for (int c = 0; c < p; ++c)
    if (g < grainflow::parallel::owned_range(N, p, c).hi) return c;
  return p - 1;
}

int owner_rank(const CartesianDecomposition& dec, int gi, int gj) {
  int coords[2] = {owner_coord(dec, 0, gi), owner_coord(dec, 1, gj)}, r = 0;
  MPI_Cart_rank(dec.comm(), coords, &r);
  return r;
}

// Fills the box's entries (its rank in the value) and ghosts (kUntouched), exchanges, and checks every entry.
void check_field(const CartesianDecomposition& dec, int layers, std::array<int, 3> extra, const char* name) {
  const std::array<int, 3> n = dec.local_cells();
  const int ghost = 2;
  Array3 a(n[0] + extra[0], n[1] + extra[1], n[2] + extra[2], ghost, kUntouched);
  for (int k = 0; k < a.nz(); ++k)
    for (int j = 0; j < a.ny(); ++j)
      for (int i = 0; i < a.nx(); ++i) {
        const auto gi = global_index(dec, 0, i, extra[0]), gj = global_index(dec, 1, j, extra[1]);
        a(i, j, k) = value_at(*gi, *gj, k, dec.rank());
      }
  HaloExchange halo(dec, layers);
  if (extra == std::array<int, 3>{0, 0, 0})
    halo.exchange_cells(a);
  else
    halo.exchange_faces(a, extra[0] ? 0 : (extra[1] ? 1 : 2));
  int bad = 0;
  for (int k = -ghost; k < a.nz() + ghost; ++k)
    for (int j = -ghost; j < a.ny() + ghost; ++j)
      for (int i = -ghost; i < a.nx() + ghost; ++i) {
        // What the exchange reaches: x and y within `layers` of the box, all stored z; there every entry
        // holds its owner's value, except outside a wall (the boundary condition's to fill).
        const bool in_k = k >= 0 && k < a.nz();
        const bool in_x = i >= -layers && i < a.nx() + layers, in_y = j >= -layers && j < a.ny() + layers;
        double expected = kUntouched;
        if (in_k && in_x && in_y) {
          const auto gi = global_index(dec, 0, i, extra[0]), gj = global_index(dec, 1, j, extra[1]);
          if (gi && gj) expected = value_at(*gi, *gj, k, owner_rank(dec, *gi, *gj));
        }
        if (a(i, j, k) != expected) {
          if (++bad <= 5)
            ADD_FAILURE() << name << " layers " << layers << " rank " << dec.rank() << " local (" << i << ", "
                          << j << ", " << k << "): " << a(i, j, k) << ", expected " << expected;
        }
      }
  EXPECT_EQ(bad, 0) << name << " layers " << layers << " rank " << dec.rank();
}

void check_all_fields(const CartesianDecomposition& dec) {
  for (int layers : {1, 2}) {
    check_field(dec, layers, {0, 0, 0}, "cells");
    check_field(dec, layers, {1, 0, 0}, "u faces");
    check_field(dec, layers, {0, 1, 0}, "v faces");
    check_field(dec, layers, {0, 0, 1}, "w faces");
  }
}

// accumulate_cells: every global cell p holds a source of integer strength v(p) that deposits v(p) w(o) into
// the cells p + o, o in {-1, 0, 1} x {-1, 0, 1} x {0}, integer weights w(o) (a grain spread over the cells it
// overlaps). The rank owning p deposits it, into its cells and its ghosts. After the accumulation every owned
// cell holds the one-process sum over its sources (wrapped across a periodic direction, none from beyond a
// wall), exactly (integers); the ghosts facing a neighbour hold 0 and the ghosts beyond a wall keep what was
// deposited there. `collapse_y`: the slab's y stored once.
void check_accumulate(const CartesianDecomposition& dec, bool collapse_y = false) {
  const std::array<int, 3> n = dec.local_cells(), N = dec.global_cells(), lo = dec.lo();
  Array3 a(n[0], n[1], n[2], 2, 0.0, {false, collapse_y, false});
  auto v = [](int gi, int gj, int k) { return 1.0 + gi + 7.0 * gj + 13.0 * k; };
  auto w = [](int ox, int oy) { return 1.0 + std::abs(ox) + 2.0 * std::abs(oy); };
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        for (int oy = -1; oy <= 1; ++oy)
          for (int ox = -1; ox <= 1; ++ox) a(i + ox, j + oy, k) += v(lo[0] + i, lo[1] + j, k) * w(ox, oy);
  HaloExchange(dec, 2).accumulate_cells(a);
  auto source = [&](int d, int g) -> std::optional<int> {  // the global index of a source, if there is one
    const int M = N[static_cast<std::size_t>(d)];
    if (dec.periodic()[static_cast<std::size_t>(d)]) return ((g % M) + M) % M;
    if (g < 0 || g >= M) return std::nullopt;
    return g;
  };
  long wrong = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        double expected = 0.0;
        for (int oy = -1; oy <= 1; ++oy)
          for (int ox = -1; ox <= 1; ++ox) {
            const auto si = source(0, lo[0] + i - ox), sj = source(1, lo[1] + j - oy);
            if (si && sj) expected += v(*si, *sj, k) * w(ox, oy);
          }
        if (a(i, j, k) != expected) ++wrong;
        EXPECT_EQ(a(i, j, k), expected) << "rank " << dec.rank() << " cell " << i << " " << j << " " << k;
        if (wrong > 5) return;
      }
  // The ghosts on a side facing a neighbour were handed on.
  for (int d = 0; d < 2; ++d) {
    if (a.stride(d) == 0) continue;
    for (int side = 0; side < 2; ++side) {
      if (dec.neighbour(d, side) == MPI_PROC_NULL) continue;
      const int g = side ? n[static_cast<std::size_t>(d)] : -1;
      const int i = d == 0 ? g : 0, j = d == 1 ? g : 0;
      EXPECT_EQ(a(i, j, 0), 0.0) << "rank " << dec.rank() << " ghost " << d << " " << side;
    }
  }
}

using grainflow::parallel::testing::world_size;

}  // namespace

TEST(HaloAccumulate, WallsEverywhereAutomaticGrid) {
  CartesianDecomposition dec(MPI_COMM_WORLD, {13, 7, 3}, {false, false, false});
  check_accumulate(dec);
}

TEST(HaloAccumulate, PeriodicXAndYAutomaticGrid) {
  CartesianDecomposition dec(MPI_COMM_WORLD, {13, 7, 3}, {true, true, false});
  check_accumulate(dec);
}

TEST(HaloAccumulate, CutsAlongYPeriodicYWallsX) {
  const int R = world_size();
  CartesianDecomposition dec(MPI_COMM_WORLD, {9, 12, 2}, {false, true, false},
                             R == 4 ? RankGrid{2, 2} : RankGrid{1, R});
  check_accumulate(dec);
}

TEST(HaloAccumulate, SlabStoredOnceAcrossY) {
  CartesianDecomposition dec(MPI_COMM_WORLD, {16, 1, 4}, {false, true, false});
  check_accumulate(dec, true);
}

TEST(HaloExchange, WallsEverywhereAutomaticGrid) {
  CartesianDecomposition dec(MPI_COMM_WORLD, {13, 7, 3}, {false, false, false});
  check_all_fields(dec);
}

TEST(HaloExchange, PeriodicXAndYAutomaticGrid) {
  CartesianDecomposition dec(MPI_COMM_WORLD, {13, 7, 3}, {true, true, false});
  check_all_fields(dec);
}

TEST(HaloExchange, CutsAlongYPeriodicYWallsX) {
  const int R = world_size();
  CartesianDecomposition dec(MPI_COMM_WORLD, {9, 12, 2}, {false, true, false},
                             R == 4 ? RankGrid{2, 2} : RankGrid{1, R});
  check_all_fields(dec);
}

TEST(HaloExchange, SlabStoredOnceAcrossY) {
  // The quasi-2-D slab: y is one periodic cell stored once (stride 0); only x is exchanged.
  CartesianDecomposition dec(MPI_COMM_WORLD, {16, 1, 4}, {false, true, false});
  const std::array<int, 3> n = dec.local_cells();
  Array3 a(n[0], 1, n[2], 2, kUntouched, {false, true, false});
  for (int k = 0; k < n[2]; ++k)
    for (int i = 0; i < n[0]; ++i) a(i, 0, k) = value_at(dec.lo()[0] + i, 0, k, dec.rank());
  HaloExchange(dec, 2).exchange_cells(a);
  for (int k = 0; k < n[2]; ++k)
    for (int i = -2; i < n[0] + 2; ++i) {
      const int g = dec.lo()[0] + i;
      const double expected = (g < 0 || g >= 16) ? kUntouched : value_at(g, 0, k, owner_rank(dec, g, 0));
      EXPECT_EQ(a(i, 5, k), expected)
          << "rank " << dec.rank() << " i " << i << " k " << k;  // any j: stride 0
    }
}

TEST(HaloExchange, RejectsAFieldOfAnotherBox) {
  CartesianDecomposition dec(MPI_COMM_WORLD, {13, 7, 3}, {false, false, false});
  const std::array<int, 3> n = dec.local_cells();
  Array3 wrong(n[0] + 1, n[1], n[2], 2);
  EXPECT_THROW(HaloExchange(dec, 1).exchange_cells(wrong), std::invalid_argument);
  Array3 thin(n[0], n[1], n[2], 1);
  EXPECT_THROW(HaloExchange(dec, 2).exchange_cells(thin), std::invalid_argument);
}
