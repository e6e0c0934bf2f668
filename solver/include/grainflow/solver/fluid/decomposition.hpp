#pragma once
// grainflow::fluid::FluidDecomposition — the fluid grid as one process sees it: its box of cells, the box's
// boundary conditions, the halo exchange that fills the ghosts facing another box, and the reductions over
// all boxes. The fluid code is written against this interface; SerialDecomposition (here, no MPI) is the
// whole grid on one process, the MPI implementation lives in grainflow_parallel
// (mpi_fluid_decomposition.hpp).
//
// Conventions a decomposition keeps:
//   - grid(): the box as a fluid::Grid (its cell counts, the global h, origin at the box's lower corner,
//     the global collapsed directions). Every box is at least kGhost + 1 cells wide along a cut direction, so
//     that a halo never reaches another box's wall face or wall ghosts.
//   - boundaries(): the global condition on a side of the box that lies on the global boundary, kNeighbour
//     on a side facing another box (both sides of a cut periodic direction). Faces on a kNeighbour side
//     are computed by both boxes from the same ghost values, so they agree bitwise without an exchange.
//   - exchange_cells(f): the ghost layers (kGhost of them) on kNeighbour sides get the neighbour's owned
//     cells, corners included; collective. fill_cell_ghosts(f, dec) then applies the boundary conditions on
//     the other sides, x, y, z as fill_cell_ghosts(f, bc) does, so every ghost holds what the undecomposed
//     grid's fill would put there.
//   - exchange_faces(f, c): the same for the face field of velocity component c; along a cut normal to c the
//     face on the cut belongs to the box above, so faces [n, n + 1 + kGhost) come from the high neighbour.
//     fill_face_ghosts(f, c, dec) then applies the boundary conditions as fill_face_ghosts(f, c, bc) does.
//   - max(v), sum(v): over all boxes, the same value on every process; sum adds the per-box partials in
//     rank order (deterministic for a fixed rank count; on one process sum(v) = v, max(v) = v).
#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/grid.hpp"

namespace grainflow::fluid {

class FluidDecomposition {
 public:
  virtual ~FluidDecomposition() = default;
  virtual const Grid& grid() const = 0;
  virtual const Boundaries& boundaries() const = 0;
  virtual void exchange_cells(Array3& f) = 0;
  virtual void exchange_faces(Array3& f, int component) = 0;
  virtual double max(double local) = 0;
  virtual double sum(double local) = 0;
};

// The whole grid on one process: no neighbours, reductions are the identity.
class SerialDecomposition final : public FluidDecomposition {
 public:
  SerialDecomposition(const Grid& g, const Boundaries& bc) : g_(g), bc_(bc) {}
  const Grid& grid() const override { return g_; }
  const Boundaries& boundaries() const override { return bc_; }
  void exchange_cells(Array3&) override {}
  void exchange_faces(Array3&, int) override {}
  double max(double local) override { return local; }
  double sum(double local) override { return local; }

 private:
  const Grid& g_;
  const Boundaries& bc_;
};

// Every ghost of a cell field: the halo from the neighbours, then the boundary conditions on the other sides.
void fill_cell_ghosts(Array3& f, FluidDecomposition& dec);
// The same for the face field of component c, and for the three components of a velocity.
void fill_face_ghosts(Array3& f, int c, FluidDecomposition& dec);
void fill_velocity_ghosts(FaceVector& u, FluidDecomposition& dec);

}  // namespace grainflow::fluid
