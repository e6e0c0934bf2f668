#pragma once
// The whole grid's fluid fields and solver state from and to the boxes of a CartesianDecomposition: what a
// run on ranks needs to write one result file and one checkpoint (the boxes gathered on one rank), and to
// start or resume the boxes from a whole-grid state (scattered from that rank).
//
// A field is a fluid::Array3 (field.hpp) on either side: the box's (local index 0 at global index lo[d]) and
// the whole grid's, each of its own padded layout. Only interior entries travel: a box sends its interior,
// all of it, and the root writes it at the box's offset. A face field has one entry more than cells along its
// normal; the face on a cut is stored by both boxes with the same value (decomposition.hpp), so writing both
// leaves the value. The ghosts are then the receiver's to fill (FluidSolver::fill_state_ghosts).
// One MPI_Gatherv or MPI_Scatterv per field, packed in (k, j, i) order.
#include <array>
#include <vector>

#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"

namespace grainflow::parallel {

class FluidTransfer {
 public:
  // Collective over dec: learns every rank's box. `dec` must outlive this.
  FluidTransfer(const CartesianDecomposition& dec, int root = 0);

  // The box field `local` into the whole-grid field `*global` (sized for the whole grid; only read on the
  // root, may be null elsewhere). Collective.
  void gather(const fluid::Array3& local, fluid::Array3* global);
  // The reverse: the root's whole-grid field into every box's interior. Collective.
  void scatter(const fluid::Array3* global, fluid::Array3& local);

  // Every box's solver state into the root's whole-grid solver `whole` (a one-process FluidSolver of the same
  // configuration; null elsewhere): time, last dt, step count and every state field, its ghosts then filled.
  // Collective.
  void gather(const fluid::FluidSolver& box, fluid::FluidSolver* whole);
  // The root's whole-grid solver's state into every box's solver, ghosts filled by the halo exchange.
  // Collective.
  void scatter(const fluid::FluidSolver* whole, fluid::FluidSolver& box);

  int root() const { return root_; }
  bool is_root() const { return dec_.rank() == root_; }

 private:
  // The interior extent of a field on rank r: the box's cells plus the field's own extra entries.
  std::array<int, 3> extent(int r, const fluid::Array3& local_like) const;

  const CartesianDecomposition& dec_;
  int root_;
  std::vector<std::array<int, 3>> lo_, cells_;  // every rank's box (global lower index, cells)
  std::vector<double> send_, recv_;
  std::vector<int> counts_, displs_;
};

}  // namespace grainflow::parallel
