#pragma once
// The pressure equation of fluid::PressureSolver on a CartesianDecomposition, solved by hypre's Struct
// interface: conjugate gradients (HYPRE_StructPCG) preconditioned by one V-cycle of PFMG, hypre's
// semi-coarsening multigrid for structured grids (Ashby & Falgout 1996, "A parallel multigrid preconditioned
// conjugate gradient algorithm for groundwater flow simulations", Nucl. Sci. Eng. 124; hypre Reference
// Manual, Struct solvers; the API pattern of hypre's examples ex3.c and ex4.c).
//
// The operator is fluid::PressureSolver's, cell by cell: with coeff[f][cell] the coefficient of the face
// f = 2 d + side of the cell, (A p)_P = diag_P p_P − Σ_nb c_nb p_nb with diag_P = Σ_f c_f over all six faces.
// A face on a non-periodic edge of the global grid has no neighbour: a non-zero coefficient there is a
// Dirichlet face (in the diagonal only). A periodic direction wraps (hypre grid periodicity); a periodic
// direction of a single cell couples a cell to itself, and like PressureSolver its off-diagonal entries are
// dropped there (its coefficients are expected to be zero: the quasi-2-D slab).
//
// Singular case: with no Dirichlet face anywhere the operator is the pure-Neumann one, singular with the
// constants as null space. The right-hand side is projected to zero mean (the consistent part of b), hypre's
// PCG runs on that consistent system, and the solution is projected to zero mean: the same answer as
// PressureSolver's. CG on a consistent positive semi-definite system converges in the range of A
// (Kaasschieter 1988, "Preconditioned conjugate gradients for solving singular systems", J. Comput. Appl.
// Math. 24). PFMG's coarsest level is relaxed, not factorised; for a singular operator its hierarchy stops
// at two cells, above the one-cell level whose diagonal is zero (distributed_pressure_solver.cpp).
//
// Sums over ranks (means, norms) are the per-rank partial sums gathered and added in rank order, so results
// are deterministic for a fixed decomposition. hypre's own reductions (inside PCG) are MPI_Allreduce, whose
// order Open MPI fixes for a given communicator size; a repeated solve is bitwise identical (tested).
#include <HYPRE_struct_ls.h>

#include <array>
#include <vector>

#include "grainflow/solver/fluid/pressure_solver.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"

namespace grainflow::parallel {

class DistributedPressureSolver {
 public:
  // `dec` must outlive the solver. Collective.
  explicit DistributedPressureSolver(const CartesianDecomposition& dec);
  ~DistributedPressureSolver();
  DistributedPressureSolver(const DistributedPressureSolver&) = delete;
  DistributedPressureSolver& operator=(const DistributedPressureSolver&) = delete;

  // coeff[2 d + side][cell]: fluid::PressureSolver::build's layout restricted to this rank's box (cells
  // x-fastest over the local box, no ghosts). The grid, its periodicity and the cell sizes are the
  // decomposition's; the cell size does not enter (hypre's Galerkin coarse operators need no h). Collective:
  // assembles the matrix and sets up PFMG.
  void build(const std::array<std::vector<double>, 6>& coeff);
  // Solves A x = b on the local box from the initial guess in x (resized to the box, zero-filled, if its size
  // differs). Stops at |b − A x| / |b| <= rel_tol (two-norm) or after max_iter iterations. The returned
  // relative residual is the true one, recomputed from x. Collective.
  fluid::PressureSolveStats solve(const std::vector<double>& b, std::vector<double>& x, double rel_tol,
                                  int max_iter);
  // r = b − A x on the local box. Collective.
  void residual(const std::vector<double>& b, const std::vector<double>& x, std::vector<double>& r);
  bool singular() const { return singular_; }

 private:
  void set_vector(HYPRE_StructVector v, const std::vector<double>& values);
  void get_vector(HYPRE_StructVector v, std::vector<double>& values);
  void project_mean(std::vector<double>& v) const;
  double global_dot(const std::vector<double>& a, const std::vector<double>& b) const;
  void destroy_solver();

  const CartesianDecomposition& dec_;
  std::array<HYPRE_Int, 3> ilower_{}, iupper_{};
  std::size_t local_size_ = 0;
  bool singular_ = false;
  bool built_ = false;
  HYPRE_StructGrid grid_ = nullptr;
  HYPRE_StructStencil stencil_ = nullptr;
  HYPRE_StructMatrix A_ = nullptr;
  HYPRE_StructVector b_ = nullptr, x_ = nullptr;
  HYPRE_StructSolver pcg_ = nullptr, pfmg_ = nullptr;
  std::vector<double> work_;
};

}  // namespace grainflow::parallel
