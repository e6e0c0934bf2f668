#pragma once
// Pressure equation solver: conjugate gradients preconditioned by one geometric multigrid V-cycle.
//
// The operator is the symmetric 7-point finite-volume Laplacian with variable face coefficients,
//   (A p)_P = diag_P p_P − Σ_nb c_nb p_nb,   diag_P = Σ_faces c_f   (Dirichlet faces keep their c_f),
// on the uniform cell-centred grid. Multigrid: cells are aggregated 2 by 2 along every direction with more
// than one cell (any size, odd sizes leave a last aggregate of one cell); restriction sums the residual over
// an aggregate, prolongation injects the coarse correction (R = Pᵀ, so the V-cycle is symmetric and usable
// as a CG preconditioner); coarse coefficients are the summed fine coefficients across an aggregate face
// scaled by h_fine/h_coarse along the face normal (a re-discretisation of the coarse operator, which
// converges much better than the plain Galerkin sum with piecewise-constant transfer). Smoother: red–black
// Gauss–Seidel, forward colour order before and reversed after the coarse correction. Each colour is updated
// from a copy, so the result is deterministic for any thread count even for odd periodic sizes.
// A purely Neumann problem (no Dirichlet face) is singular: the right-hand side and every preconditioned
// residual are projected to zero mean, and the solution is returned with zero mean.
#include <array>
#include <vector>

namespace grainflow::fluid {

struct PressureSolveStats {
  int iterations = 0;
  double relative_residual = 0.0;  // |b − A x| / |b| at exit
  bool converged = false;
};

class PressureSolver {
 public:
  // coeff[2 d + side][cell]: coefficient of the face on that side of the cell (cells x-fastest, no ghosts).
  // For a periodic direction the face on the low side of cell 0 couples to cell n − 1. On a non-periodic
  // boundary a non-zero coefficient is a Dirichlet face (its boundary value goes into the right-hand side).
  void build(std::array<int, 3> n, std::array<bool, 3> periodic,
             const std::array<std::vector<double>, 6>& coeff, std::array<double, 3> h);
  // Solves A x = b from the initial guess in x.
  PressureSolveStats solve(const std::vector<double>& b, std::vector<double>& x, double rel_tol,
                           int max_iter);
  // r = b − A x on the finest level.
  void residual(const std::vector<double>& b, const std::vector<double>& x, std::vector<double>& r) const;
  bool singular() const { return singular_; }
  int levels() const { return static_cast<int>(levels_.size()); }

 private:
  struct Level {
    std::array<int, 3> n{1, 1, 1};
    std::array<bool, 3> periodic{false, false, false};
    std::array<double, 3> h{1, 1, 1};
    std::array<std::vector<double>, 6> c;
    std::array<std::vector<double>, 6> off;  // c with missing (boundary) neighbours zeroed
    std::vector<double> diag;
    std::vector<double> x, b, r, tmp;  // work vectors
    std::vector<int> to_coarse;        // fine cell -> aggregate on the next level
    std::array<bool, 3> coarsened{false, false, false};
    int size() const { return n[0] * n[1] * n[2]; }
  };
  void apply(const Level& L, const std::vector<double>& x, std::vector<double>& y) const;
  void smooth(Level& L, int colour_first, int sweeps);
  void vcycle(std::size_t l);
  void coarsen(std::size_t l, Level* reuse);
  void project_mean(std::vector<double>& v) const;

  std::vector<Level> levels_;
  bool singular_ = false;
  std::vector<double> r_, z_, p_, q_;
};

}  // namespace grainflow::fluid
