#pragma once
// The rank grid of the fluid's Cartesian decomposition and the cell range each rank owns. Pure functions, no
// MPI: the choice is the same on every rank and testable without a launcher.
//
// The grid is cut along x (the flow) and y (across the tank) into px × py boxes; z (up) is never cut.
// Cells are split as evenly as possible: along d, rank coordinate r of p owns [⌊r n/p⌋, ⌊(r+1) n/p⌋), so box
// sizes differ by at most one cell.
#include <array>

namespace grainflow::parallel {

struct RankGrid {
  int px = 1, py = 1;
  int ranks() const { return px * py; }
};

// The px × py = ranks factorisation with the least cut area (the cells of the cut faces, (px − 1) ny nz +
// (py − 1) nx nz, which is what a halo exchange moves) and every box at least `min_width` cells wide along a
// cut direction (one that has more than one box). Ties go to more cuts along x. Throws std::invalid_argument
// when no factorisation fits the grid.
RankGrid choose_rank_grid(int ranks, std::array<int, 3> cells, int min_width = 1);

// A requested rank grid (px, py > 0) checked against the rank count and the grid (every box at least
// `min_width` cells wide along a cut direction); throws std::invalid_argument naming what does not fit.
RankGrid checked_rank_grid(RankGrid requested, int ranks, std::array<int, 3> cells, int min_width = 1);

// Cells [lo, hi) along a direction of n cells owned by rank coordinate r of p.
struct CellRange {
  int lo = 0, hi = 0;
  int size() const { return hi - lo; }
};
CellRange owned_range(int n, int p, int r);

}  // namespace grainflow::parallel
