#pragma once
// grainflow::fluid::FluidDecomposition — the fluid grid as one process sees it: its box of cells, the box's
// boundary conditions, the halo exchange that fills the ghosts facing another box, and the reductions over
// all boxes. The fluid code is written against this interface; SerialDecomposition (here, no MPI) is the
// whole grid on one process, the MPI implementation lives in grainflow_parallel
// (mpi_fluid_decomposition.hpp).
//
// Conventions a decomposition keeps:
//   - grid(): the box as a fluid::Grid (its cell counts, the global h, origin at the box's lower corner,
//     the global collapsed directions). Every box is at least kGhost cells wide along a cut direction.
//   - boundaries(): the global condition on a side of the box that lies on the global boundary, kNeighbour
//     on a side facing another box (both sides of a cut periodic direction). Faces on a kNeighbour side
//     are computed by both boxes from the same ghost values, so they agree bitwise without an exchange.
//   - exchange_cells(f): the ghost layers (kGhost of them) on kNeighbour sides get the neighbour's owned
//     cells, corners included; collective. fill_cell_ghosts(f, dec) then applies the boundary conditions on
//     the other sides, x, y, z as fill_cell_ghosts(f, bc) does, so every ghost holds what the undecomposed
//     grid's fill would put there.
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
  double max(double local) override { return local; }
  double sum(double local) override { return local; }

 private:
  const Grid& g_;
  const Boundaries& bc_;
};

// Every ghost of a cell field: the halo from the neighbours, then the boundary conditions on the other sides.
void fill_cell_ghosts(Array3& f, FluidDecomposition& dec);

}  // namespace grainflow::fluid
