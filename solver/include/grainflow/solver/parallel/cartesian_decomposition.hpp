#pragma once
// The fluid grid cut into px × py boxes (x and y; z is never cut), one per rank of an MPI communicator.
//
// The ranks form an MPI Cartesian topology (MPI_Cart_create, row-major: rank = cx py + cy, no reordering)
// with the grid's periodic directions periodic. Each rank owns the cells [lo[d], hi[d]) of the global grid
// (rank_grid.hpp's even split; z: all cells). Its fields are fluid::Array3 of the box's size with their
// ghost layers (field.hpp: x-fastest, local index 0 is global index lo[d]); halo_exchange.hpp fills the
// ghosts from the neighbours.
#include <mpi.h>

#include <array>
#include <vector>

#include "grainflow/solver/parallel/rank_grid.hpp"

namespace grainflow::parallel {

class CartesianDecomposition {
 public:
  // `grid`: px × py from choose_rank_grid when {0, 0}, else the requested one (checked_rank_grid).
  // Collective over `comm`; MPI_Cart_create gives the decomposition a communicator of its own (its own
  // message space), freed with it.
  CartesianDecomposition(MPI_Comm comm, std::array<int, 3> cells, std::array<bool, 3> periodic,
                         RankGrid grid = {0, 0});
  // The same with the boxes' cell planes given along x and y (splits[d]: 0 = s[0] < s[1] < ... < s[p] =
  // cells[d], p the ranks along d; the rank grid is their count): uneven boxes, e.g. following the grains'
  // work in a coupled run. Throws std::invalid_argument for planes that are not increasing from 0 to the
  // cell count, or whose counts do not multiply to the communicator's size.
  CartesianDecomposition(MPI_Comm comm, std::array<int, 3> cells, std::array<bool, 3> periodic,
                         const std::array<std::vector<int>, 2>& splits);
  ~CartesianDecomposition();
  CartesianDecomposition(const CartesianDecomposition&) = delete;
  CartesianDecomposition& operator=(const CartesianDecomposition&) = delete;

  MPI_Comm comm() const { return cart_; }
  int rank() const { return rank_; }
  int ranks() const { return grid_.ranks(); }
  RankGrid rank_grid() const { return grid_; }
  std::array<int, 2> coords() const { return coords_; }
  const std::array<int, 3>& global_cells() const { return cells_; }
  const std::array<bool, 3>& periodic() const { return periodic_; }
  // Owned box in global cell indices: [lo, hi).
  const std::array<int, 3>& lo() const { return lo_; }
  const std::array<int, 3>& hi() const { return hi_; }
  // The cell planes of every box along x (d = 0) and y (d = 1): splits(d)[r] .. splits(d)[r + 1] for rank
  // coordinate r.
  const std::vector<int>& splits(int d) const { return splits_[static_cast<std::size_t>(d)]; }
  std::array<int, 3> local_cells() const { return {hi_[0] - lo_[0], hi_[1] - lo_[1], hi_[2] - lo_[2]}; }
  // Rank of the neighbour on side (0 low, 1 high) along d (0 = x, 1 = y); MPI_PROC_NULL at a non-periodic
  // edge of the grid; this rank itself along a periodic direction with one rank.
  int neighbour(int d, int side) const { return nb_[static_cast<std::size_t>(2 * d + side)]; }
  // Whether the box touches the low (side 0) or high (side 1) boundary of the global grid along d.
  bool at_global_boundary(int d, int side) const;

 private:
  MPI_Comm cart_ = MPI_COMM_NULL;
  int rank_ = 0;
  RankGrid grid_;
  std::array<int, 2> coords_{0, 0};
  std::array<int, 3> cells_{1, 1, 1};
  std::array<bool, 3> periodic_{false, false, false};
  std::array<int, 3> lo_{0, 0, 0}, hi_{1, 1, 1};
  std::array<std::vector<int>, 2> splits_;
  void set_up(MPI_Comm comm);  // the topology, coordinates, box and neighbours from grid_ and splits_
  std::array<int, 4> nb_{MPI_PROC_NULL, MPI_PROC_NULL, MPI_PROC_NULL, MPI_PROC_NULL};
};

}  // namespace grainflow::parallel
