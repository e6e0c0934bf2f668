// The Cartesian decomposition of the fluid grid over MPI ranks; see cartesian_decomposition.hpp.
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"

#include <stdexcept>
#include <string>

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
  const std::array<int, 2> p{grid_.px, grid_.py};
  for (std::size_t d = 0; d < 2; ++d)
    for (int r = 0; r <= p[d]; ++r)
      splits_[d].push_back(r < p[d] ? owned_range(cells[d], p[d], r).lo : cells[d]);
  set_up(comm);
}

CartesianDecomposition::CartesianDecomposition(MPI_Comm comm, std::array<int, 3> cells,
                                               std::array<bool, 3> periodic,
                                               const std::array<std::vector<int>, 2>& splits)
    : cells_(cells), periodic_(periodic), splits_(splits) {
  for (int c : cells)
    if (c < 1) throw std::invalid_argument("CartesianDecomposition: every direction needs >= 1 cell");
  for (std::size_t d = 0; d < 2; ++d) {
    const std::vector<int>& s = splits_[d];
    bool ok = s.size() >= 2 && s.front() == 0 && s.back() == cells[d];
    for (std::size_t k = 0; ok && k + 1 < s.size(); ++k) ok = s[k] < s[k + 1];
    if (!ok)
      throw std::invalid_argument("CartesianDecomposition: the cell planes along " +
                                  std::string(d == 0 ? "x" : "y") + " must increase from 0 to " +
                                  std::to_string(cells[d]));
  }
  grid_ = {static_cast<int>(splits_[0].size()) - 1, static_cast<int>(splits_[1].size()) - 1};
  int size = 0;
  MPI_Comm_size(comm, &size);
  if (grid_.ranks() != size)
    throw std::invalid_argument("CartesianDecomposition: " + std::to_string(grid_.px) + " x " +
                                std::to_string(grid_.py) + " boxes for " + std::to_string(size) + " ranks");
  set_up(comm);
}

void CartesianDecomposition::set_up(MPI_Comm comm) {
  const int dims[2] = {grid_.px, grid_.py};
  const int periods[2] = {periodic_[0] ? 1 : 0, periodic_[1] ? 1 : 0};
  MPI_Cart_create(comm, 2, dims, periods, /*reorder=*/0, &cart_);
  MPI_Comm_rank(cart_, &rank_);
  MPI_Cart_coords(cart_, rank_, 2, coords_.data());
  for (int d = 0; d < 2; ++d) {
    const auto du = static_cast<std::size_t>(d);
    lo_[du] = splits_[du][static_cast<std::size_t>(coords_[du])];
    hi_[du] = splits_[du][static_cast<std::size_t>(coords_[du]) + 1];
    MPI_Cart_shift(cart_, d, 1, &nb_[2 * du], &nb_[2 * du + 1]);
  }
  lo_[2] = 0;
  hi_[2] = cells_[2];
}

CartesianDecomposition::~CartesianDecomposition() {
  if (cart_ != MPI_COMM_NULL) MPI_Comm_free(&cart_);
}

bool CartesianDecomposition::at_global_boundary(int d, int side) const {
  const auto du = static_cast<std::size_t>(d);
  return side == 0 ? lo_[du] == 0 : hi_[du] == cells_[du];
}

}  // namespace grainflow::parallel
