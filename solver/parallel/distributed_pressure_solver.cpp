// hypre Struct PCG + PFMG for the pressure equation on a CartesianDecomposition; see
// distributed_pressure_solver.hpp.
#include "grainflow/solver/parallel/distributed_pressure_solver.hpp"

#include <HYPRE_utilities.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "grainflow/solver/parallel/rank_ordered_sum.hpp"

namespace grainflow::parallel {

namespace {

// Stencil entry 0 is the cell itself, entry 1 + f the neighbour across face f = 2 d + side.
constexpr int kStencilSize = 7;
constexpr int kOffsets[kStencilSize][3] = {{0, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0},
                                           {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

// PFMG as a preconditioner: one V-cycle from a zero guess, symmetric red/black Gauss-Seidel (red-black
// before, black-red after the coarse correction, so the preconditioner is symmetric as CG needs), one sweep
// each side, Galerkin coarse operators (hypre's default RAP). Against PFMG's default weighted Jacobi on the
// 120 x 40 x 60 bench problem (tol 1e-8, one rank): 18 iterations instead of 14 and a slower solve (0.127 s
// against 0.111 s), but a faster setup (0.07 s against 0.18 s), which a run pays every time step.
constexpr int kPfmgRelaxSymmetricRedBlack = 2;
constexpr int kPfmgSweeps = 1;

void check(HYPRE_Int err, const char* what) {
  if (err != 0) {
    char msg[256] = {0};
    HYPRE_DescribeError(err, msg);
    HYPRE_ClearAllErrors();
    throw std::runtime_error(std::string("hypre: ") + what + ": " + msg);
  }
}

// PFMG halves one direction per level until every direction has one cell. On the pure-Neumann operator that
// last single-cell level has a zero diagonal (no neighbours, no Dirichlet face: its Galerkin row sums to
// zero), and PCG broke down with it (measured on an all-wall 24 x 12 x 16 box: stopped after 9–11
// iterations at relative residuals of 2e-6 to 9e-6). For the singular case the hierarchy stops one level
// earlier, at two cells, a singular but consistent 2 x 2 system that relaxation handles. A full hierarchy has
// 1 + Σ_d ceil(log2 n_d) levels; a periodic direction PFMG cannot halve only makes it shorter.
int levels_above_single_cell(const std::array<int, 3>& n) {
  int halvings = 0;
  for (int m : n)
    for (; m > 1; m = (m + 1) / 2) ++halvings;
  return std::max(1, halvings);
}

void ensure_hypre_initialised() {
  static const bool done = [] {
    HYPRE_Init();
    return true;
  }();
  (void)done;
}

}  // namespace

DistributedPressureSolver::DistributedPressureSolver(const CartesianDecomposition& dec) : dec_(dec) {
  ensure_hypre_initialised();
  local_size_ = 1;
  std::array<HYPRE_Int, 3> period{0, 0, 0};
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    ilower_[du] = dec.lo()[du];
    iupper_[du] = dec.hi()[du] - 1;
    local_size_ *= static_cast<std::size_t>(dec.hi()[du] - dec.lo()[du]);
    if (dec.periodic()[du] && dec.global_cells()[du] > 1) period[du] = dec.global_cells()[du];
  }
  check(HYPRE_StructGridCreate(dec.comm(), 3, &grid_), "StructGridCreate");
  check(HYPRE_StructGridSetExtents(grid_, ilower_.data(), iupper_.data()), "StructGridSetExtents");
  check(HYPRE_StructGridSetPeriodic(grid_, period.data()), "StructGridSetPeriodic");
  check(HYPRE_StructGridAssemble(grid_), "StructGridAssemble");
  check(HYPRE_StructStencilCreate(3, kStencilSize, &stencil_), "StructStencilCreate");
  for (int e = 0; e < kStencilSize; ++e) {
    HYPRE_Int off[3] = {kOffsets[e][0], kOffsets[e][1], kOffsets[e][2]};
    check(HYPRE_StructStencilSetElement(stencil_, e, off), "StructStencilSetElement");
  }
  for (HYPRE_StructVector* v : {&b_, &x_}) {
    check(HYPRE_StructVectorCreate(dec.comm(), grid_, v), "StructVectorCreate");
    check(HYPRE_StructVectorInitialize(*v), "StructVectorInitialize");
    check(HYPRE_StructVectorAssemble(*v), "StructVectorAssemble");
  }
  work_.assign(local_size_, 0.0);
}

DistributedPressureSolver::~DistributedPressureSolver() {
  destroy_solver();
  if (x_) HYPRE_StructVectorDestroy(x_);
  if (b_) HYPRE_StructVectorDestroy(b_);
  if (stencil_) HYPRE_StructStencilDestroy(stencil_);
  if (grid_) HYPRE_StructGridDestroy(grid_);
}

void DistributedPressureSolver::destroy_solver() {
  if (pcg_) HYPRE_StructPCGDestroy(pcg_);
  if (pfmg_) HYPRE_StructPFMGDestroy(pfmg_);
  if (A_) HYPRE_StructMatrixDestroy(A_);
  pcg_ = pfmg_ = nullptr;
  A_ = nullptr;
  built_ = false;
}

void DistributedPressureSolver::build(const std::array<std::vector<double>, 6>& coeff) {
  for (const auto& c : coeff)
    if (c.size() != local_size_) throw std::invalid_argument("DistributedPressureSolver: coefficient size");
  destroy_solver();
  const std::array<int, 3> n = dec_.local_cells(), lo = dec_.lo(), N = dec_.global_cells();
  const std::array<bool, 3> per = dec_.periodic();
  // Row values, stencil entries fastest (HYPRE_StructMatrixSetBoxValues' layout), cells x-fastest.
  std::vector<double> values(local_size_ * kStencilSize, 0.0);
  double dirichlet = 0.0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto m = static_cast<std::size_t>(i + n[0] * (j + n[1] * k));
        const std::array<int, 3> g{lo[0] + i, lo[1] + j, lo[2] + k};
        double diag = 0.0;
        for (int f = 0; f < 6; ++f) {
          const auto d = static_cast<std::size_t>(f / 2);
          const double c = coeff[static_cast<std::size_t>(f)][m];
          diag += c;
          const int q = g[d] + ((f % 2) ? 1 : -1);
          const bool outside = q < 0 || q >= N[d];
          if (outside && !per[d]) {
            dirichlet += c;  // no neighbour: a Dirichlet face
            continue;
          }
          if (N[d] == 1) continue;  // single periodic cell: the self-coupling is dropped (see the header)
          values[m * kStencilSize + 1 + static_cast<std::size_t>(f)] = -c;
        }
        values[m * kStencilSize] = diag;
      }
  singular_ = !(rank_ordered_sum(dec_.comm(), dirichlet) > 0.0);

  check(HYPRE_StructMatrixCreate(dec_.comm(), grid_, stencil_, &A_), "StructMatrixCreate");
  check(HYPRE_StructMatrixInitialize(A_), "StructMatrixInitialize");
  HYPRE_Int entries[kStencilSize];
  for (int e = 0; e < kStencilSize; ++e) entries[e] = e;
  check(HYPRE_StructMatrixSetBoxValues(A_, ilower_.data(), iupper_.data(), kStencilSize, entries,
                                       values.data()),
        "StructMatrixSetBoxValues");
  check(HYPRE_StructMatrixAssemble(A_), "StructMatrixAssemble");

  check(HYPRE_StructPCGCreate(dec_.comm(), &pcg_), "StructPCGCreate");
  HYPRE_StructPCGSetTwoNorm(pcg_, 1);  // stop on |r|_2 / |b|_2, PressureSolver's criterion
  HYPRE_StructPCGSetRelChange(pcg_, 0);
  HYPRE_StructPCGSetPrintLevel(pcg_, 0);
  HYPRE_StructPCGSetLogging(pcg_, 1);
  check(HYPRE_StructPFMGCreate(dec_.comm(), &pfmg_), "StructPFMGCreate");
  HYPRE_StructPFMGSetMaxIter(pfmg_, 1);
  HYPRE_StructPFMGSetTol(pfmg_, 0.0);
  HYPRE_StructPFMGSetZeroGuess(pfmg_);
  HYPRE_StructPFMGSetRelaxType(pfmg_, kPfmgRelaxSymmetricRedBlack);
  HYPRE_StructPFMGSetNumPreRelax(pfmg_, kPfmgSweeps);
  HYPRE_StructPFMGSetNumPostRelax(pfmg_, kPfmgSweeps);
  if (singular_) HYPRE_StructPFMGSetMaxLevels(pfmg_, levels_above_single_cell(N));
  HYPRE_StructPCGSetPrecond(pcg_, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, pfmg_);
  check(HYPRE_StructPCGSetup(pcg_, A_, b_, x_), "StructPCGSetup");
  built_ = true;
}

void DistributedPressureSolver::set_vector(HYPRE_StructVector v, const std::vector<double>& values) {
  // SetBoxValues takes a non-const pointer but only reads it.
  check(HYPRE_StructVectorSetBoxValues(v, ilower_.data(), iupper_.data(), const_cast<double*>(values.data())),
        "StructVectorSetBoxValues");
  check(HYPRE_StructVectorAssemble(v), "StructVectorAssemble");
}

void DistributedPressureSolver::get_vector(HYPRE_StructVector v, std::vector<double>& values) {
  values.resize(local_size_);
  check(HYPRE_StructVectorGetBoxValues(v, ilower_.data(), iupper_.data(), values.data()),
        "StructVectorGetBoxValues");
}

double DistributedPressureSolver::global_dot(const std::vector<double>& a,
                                             const std::vector<double>& b) const {
  double s = 0.0;
  for (std::size_t m = 0; m < a.size(); ++m) s += a[m] * b[m];
  return rank_ordered_sum(dec_.comm(), s);
}

void DistributedPressureSolver::project_mean(std::vector<double>& v) const {
  double s = 0.0;
  for (double a : v) s += a;
  const std::array<int, 3> N = dec_.global_cells();
  const double cells = static_cast<double>(N[0]) * N[1] * N[2];
  const double mean = rank_ordered_sum(dec_.comm(), s) / cells;
  for (double& a : v) a -= mean;
}

void DistributedPressureSolver::residual(const std::vector<double>& b, const std::vector<double>& x,
                                         std::vector<double>& r) {
  if (!built_) throw std::logic_error("DistributedPressureSolver: residual before build");
  set_vector(b_, b);
  set_vector(x_, x);
  check(HYPRE_StructMatrixMatvec(-1.0, A_, x_, 1.0, b_), "StructMatrixMatvec");  // b_ := b − A x
  get_vector(b_, r);
}

fluid::PressureSolveStats DistributedPressureSolver::solve(const std::vector<double>& b_in,
                                                           std::vector<double>& x, double rel_tol,
                                                           int max_iter) {
  if (!built_) throw std::logic_error("DistributedPressureSolver: solve before build");
  if (b_in.size() != local_size_) throw std::invalid_argument("DistributedPressureSolver: rhs size");
  fluid::PressureSolveStats st;
  std::vector<double>& b = work_;
  b = b_in;
  if (singular_) project_mean(b);
  if (x.size() != local_size_) x.assign(local_size_, 0.0);
  const double bnorm = std::sqrt(global_dot(b, b));
  if (bnorm == 0.0) {
    std::fill(x.begin(), x.end(), 0.0);
    st.converged = true;
    return st;
  }
  HYPRE_StructPCGSetTol(pcg_, rel_tol);
  HYPRE_StructPCGSetMaxIter(pcg_, max_iter);
  set_vector(b_, b);
  set_vector(x_, x);
  // hypre returns an error code when it stops at max_iter (HYPRE_ERROR_CONV): that is a non-converged
  // solve, reported in the stats, not an exception.
  const HYPRE_Int err = HYPRE_StructPCGSolve(pcg_, A_, b_, x_);
  const bool hit_max_iter = err != 0 && HYPRE_CheckError(err, HYPRE_ERROR_CONV);
  if (err != 0 && !hit_max_iter) check(err, "StructPCGSolve");
  HYPRE_ClearAllErrors();
  HYPRE_Int iters = 0;
  HYPRE_StructPCGGetNumIterations(pcg_, &iters);
  st.iterations = static_cast<int>(iters);
  get_vector(x_, x);
  if (singular_) project_mean(x);
  // The true residual of the returned x (PCG's own is the recursively updated one).
  std::vector<double> r;
  residual(b, x, r);
  st.relative_residual = std::sqrt(global_dot(r, r)) / bnorm;
  st.converged = !hit_max_iter || st.relative_residual <= rel_tol;
  return st;
}

}  // namespace grainflow::parallel
