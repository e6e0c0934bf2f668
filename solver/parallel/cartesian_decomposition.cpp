// The Cartesian decomposition of the fluid grid over MPI ranks; see cartesian_decomposition.hpp.
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"

#include <stdexcept>

namespace grainflow::parallel {

CartesianDecomposition::CartesianDecomposition(MPI_Comm comm, std::array<int, 3> cells,
                                               std::array<bool, 3> periodic, RankGrid grid)
    : cells_(cells), periodic_(periodic) {
  for (int c : cells)
    if (c < 1) throw std::invalid_argument("CartesianDecomposition: every direction needs >= 1 cell");
  int size = 0;
  MPI_Comm_size(comm, &size);
  grid_ =
      (grid.px == 0 && grid.py == 0) ? choose_rank_grid(size, cells) : checked_rank_grid(grid, size, cells);
  const int dims[2] = {grid_.px, grid_.py};
  const int periods[2] = {periodic[0] ? 1 : 0, periodic[1] ? 1 : 0};
  MPI_Cart_create(comm, 2, dims, periods, /*reorder=*/0, &cart_);
  MPI_Comm_rank(cart_, &rank_);
  MPI_Cart_coords(cart_, rank_, 2, coords_.data());
  const std::array<int, 2> p{grid_.px, grid_.py};
  for (int d = 0; d < 2; ++d) {
    const auto du = static_cast<std::size_t>(d);
    const CellRange r = owned_range(cells[du], p[du], coords_[du]);
    lo_[du] = r.lo;
    hi_[du] = r.hi;
    MPI_Cart_shift(cart_, d, 1, &nb_[2 * du], &nb_[2 * du + 1]);
  }
  lo_[2] = 0;
  hi_[2] = cells[2];
}

CartesianDecomposition::~CartesianDecomposition() {
  if (cart_ != MPI_COMM_NULL) MPI_Comm_free(&cart_);
}

bool CartesianDecomposition::at_global_boundary(int d, int side) const {
  const auto du = static_cast<std::size_t>(d);
  return side == 0 ? lo_[du] == 0 : hi_[du] == cells_[du];
}

}  // namespace grainflow::parallel
