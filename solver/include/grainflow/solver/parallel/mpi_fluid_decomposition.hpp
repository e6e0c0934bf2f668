#pragma once
// grainflow::parallel::MpiFluidDecomposition — fluid::FluidDecomposition (fluid/decomposition.hpp) on the
// boxes of a CartesianDecomposition: the box's Grid and boundary conditions (kNeighbour on every side facing
// another rank's box), kGhost layers of halo exchanged by HaloExchange, the maximum by MPI_Allreduce (exact
// in any order) and the sum by rank_ordered_sum.
//
// The side of a box is kNeighbour where the decomposition cuts that direction (more than one rank along it)
// and a neighbour exists: between two boxes, and on both sides of a cut periodic direction. A periodic
// direction with one rank along it stays kPeriodic (the boundary fill wraps it, as on one process).
//
// The pressure solver: on more than one rank, DistributedPressureSolver (hypre Struct PCG with PFMG); on one
// rank fluid::PressureSolver, the one-process solver, which is faster there. Both stop at the same relative
// residual, so they agree to the solver tolerance (test_distributed_pressure_solver).
#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/decomposition.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"
#include "grainflow/solver/parallel/halo_exchange.hpp"

namespace grainflow::parallel {

class MpiFluidDecomposition final : public fluid::FluidDecomposition {
 public:
  static constexpr int kMinCutWidth = fluid::kGhost + 1;  // cells of a box along a cut direction, at least

  // `global`: the whole grid (FluidSolver's grid(), collapsed directions set); `bc`: its boundaries. `dec`
  // must be of the same cells and periodicity and outlive this. Throws std::invalid_argument when a box is
  // narrower than kMinCutWidth cells along a cut direction.
  MpiFluidDecomposition(const CartesianDecomposition& dec, const fluid::Grid& global,
                        const fluid::Boundaries& bc);

  const fluid::Grid& grid() const override { return local_; }
  const fluid::Boundaries& boundaries() const override { return bc_; }
  void exchange_cells(fluid::Array3& f) override { halo_.exchange_cells(f); }
  void exchange_faces(fluid::Array3& f, int component) override { halo_.exchange_faces(f, component); }
  double max(double local) override;
  double sum(double local) override;
  std::unique_ptr<fluid::PressureEquationSolver> make_pressure_solver() const override;

  const CartesianDecomposition& cartesian() const { return dec_; }

 private:
  const CartesianDecomposition& dec_;
  fluid::Grid local_;
  fluid::Boundaries bc_;
  HaloExchange halo_;
};

}  // namespace grainflow::parallel
