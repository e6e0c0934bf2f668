#pragma once
// Halo exchange of the fluid's padded fields (fluid::Array3, field.hpp) between the boxes of a
// CartesianDecomposition: the ghost layers along x and y that face a neighbour box get the neighbour's owned
// values.
//
// Layout on a rank: an Array3 of the box's local size, local index 0 at global index lo[d], ghost layers on
// every side (any count >= the exchanged `layers`). Along a cut direction d:
//   cell field:  owned cells [0, n); ghosts [-L, 0) <- the low neighbour's cells [n_lo − L, n_lo),
//                ghosts [n, n + L) <- the high neighbour's cells [0, L);
//   face field of the component normal to d (n + 1 faces, face i between cells i − 1 and i): the face on
//                a cut is stored by both boxes and belongs to the box above it, as a periodic wrap's face n
//                is face 0 in fluid::fill_face_ghosts; faces [n, n + 1 + L) <- the high neighbour's [0, 1 +
//                L), ghosts [-L, 0) <- the low neighbour's faces [n_lo − L, n_lo).
// The other components of a face vector are cell-like along d. x is exchanged first, then y over the whole
// padded x range (ghosts included), so the corner ghosts come from the diagonal neighbour in two hops. Every
// index along z is sent as stored (z is not cut: its ghosts are the physical boundary's).
// A periodic direction wraps (MPI_Cart_shift's periodic neighbour; a direction with one rank exchanges with
// itself). On a non-periodic edge of the grid the ghosts are left alone: the boundary conditions
// (fluid::fill_cell_ghosts / fill_face_ghosts) fill them. A direction stored once (Array3's collapsed,
// stride 0: the quasi-2-D slab) has nothing to exchange.
// Each message is one MPI_Sendrecv of a packed buffer (k, j, i order), one per direction and side.
#include <array>
#include <vector>

#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"

namespace grainflow::parallel {

class HaloExchange {
 public:
  // `layers` >= 1 ghost layers exchanged on each side; every box must be at least `layers` cells wide
  // along a cut direction (checked at exchange). `dec` must outlive the exchange.
  HaloExchange(const CartesianDecomposition& dec, int layers);

  // A cell-centred field of the box's local cells. Collective over the decomposition.
  void exchange_cells(fluid::Array3& field);
  // The reverse: what this box deposited in its ghost cells (a grain's volume or force spread over the cells
  // it overlaps, some of them a neighbour's) is added to the owner's cells, and those ghosts are set to 0.
  // The adjoint of exchange_cells: y first over the padded x range, then x over the box's y cells, so a
  // corner ghost reaches the diagonal neighbour in two hops; z is not cut (its ghosts stay). Along a
  // periodic direction with one rank the ghosts wrap onto the box's own opposite cells; at a non-periodic
  // edge of the grid they stay (what lies beyond a wall). Collective.
  void accumulate_cells(fluid::Array3& field);
  // The face field of velocity component `component` (0 x, 1 y, 2 z). Collective.
  void exchange_faces(fluid::Array3& field, int component);
  void exchange_faces(fluid::FaceVector& u);

  int layers() const { return layers_; }

 private:
  // extra[d]: 1 where the field has n + 1 entries along d (faces normal to d), else 0.
  void exchange(fluid::Array3& field, std::array<int, 3> extra);
  void check(const fluid::Array3& field, std::array<int, 3> extra) const;
  void accumulate_direction(fluid::Array3& field, int d);
  void exchange_direction(fluid::Array3& field, int d, int extra);

  const CartesianDecomposition& dec_;
  int layers_;
  std::vector<double> send_, recv_;
};

}  // namespace grainflow::parallel
