// The fluid decomposition over MPI ranks; see mpi_fluid_decomposition.hpp.
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"

#include <stdexcept>
#include <string>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/parallel/distributed_pressure_solver.hpp"
#include "grainflow/solver/parallel/rank_ordered_sum.hpp"

namespace grainflow::parallel {

namespace {

class HyprePressureEquationSolver final : public fluid::PressureEquationSolver {
 public:
  explicit HyprePressureEquationSolver(const CartesianDecomposition& dec) : solver_(dec) {}
  void build(const std::array<std::vector<double>, 6>& coeff) override { solver_.build(coeff); }
  fluid::PressureSolveStats solve(const std::vector<double>& b, std::vector<double>& x, double rel_tol,
                                  int max_iter) override {
    return solver_.solve(b, x, rel_tol, max_iter);
  }

 private:
  DistributedPressureSolver solver_;
};

}  // namespace

MpiFluidDecomposition::MpiFluidDecomposition(const CartesianDecomposition& dec, const fluid::Grid& global,
                                             const fluid::Boundaries& bc)
    : dec_(dec), local_(global), bc_(bc), halo_(dec, fluid::kGhost) {
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    if (dec.global_cells()[du] != global.n[du] || dec.periodic()[du] != bc.periodic(d))
      throw std::invalid_argument("MpiFluidDecomposition: the decomposition is of another grid");
    local_.n[du] = dec.hi()[du] - dec.lo()[du];
    local_.origin[du] = global.origin[du] + dec.lo()[du] * global.h[du];
  }
  const RankGrid rg = dec.rank_grid();
  for (int d = 0; d < 2; ++d) {
    if ((d == 0 ? rg.px : rg.py) == 1) continue;
    // kGhost + 1: a halo of kGhost layers then never reaches the neighbour's wall face or wall ghosts, the
    // entries whose value on one process the boundary fill writes after the other directions' (a wall face
    // in an x-ghost column is 0 there, not the x wall's mirror).
    if (local_.n[static_cast<std::size_t>(d)] < kMinCutWidth)
      throw std::invalid_argument("MpiFluidDecomposition: a box is narrower than " +
                                  std::to_string(kMinCutWidth) + " cells along cut direction " +
                                  std::to_string(d));
    for (int side = 0; side < 2; ++side)
      if (dec.neighbour(d, side) != MPI_PROC_NULL) bc_.at(d, side).kind = fluid::BcKind::kNeighbour;
  }
}

double MpiFluidDecomposition::max(double local) {
  double m = local;
  MPI_Allreduce(&local, &m, 1, MPI_DOUBLE, MPI_MAX, dec_.comm());
  return m;
}

double MpiFluidDecomposition::sum(double local) {
  return rank_ordered_sum(dec_.comm(), local);
}

std::unique_ptr<fluid::PressureEquationSolver> MpiFluidDecomposition::make_pressure_solver() const {
  if (dec_.ranks() == 1) return std::make_unique<fluid::SerialPressureEquationSolver>(local_, bc_);
  return std::make_unique<HyprePressureEquationSolver>(dec_);
}

}  // namespace grainflow::parallel
