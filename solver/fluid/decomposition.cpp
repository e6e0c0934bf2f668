// Ghost filling through a FluidDecomposition; see decomposition.hpp.
#include "grainflow/solver/fluid/decomposition.hpp"

#include "grainflow/solver/fluid/boundary.hpp"

namespace grainflow::fluid {

SerialPressureEquationSolver::SerialPressureEquationSolver(const Grid& g, const Boundaries& bc)
    : n_(g.n), periodic_{bc.periodic(0), bc.periodic(1), bc.periodic(2)}, h_(g.h) {}

void SerialPressureEquationSolver::build(const std::array<std::vector<double>, 6>& coeff) {
  solver_.build(n_, periodic_, coeff, h_);
}

PressureSolveStats SerialPressureEquationSolver::solve(const std::vector<double>& b, std::vector<double>& x,
                                                       double rel_tol, int max_iter) {
  return solver_.solve(b, x, rel_tol, max_iter);
}

void fill_cell_ghosts(Array3& f, FluidDecomposition& dec) {
  dec.exchange_cells(f);
  fill_cell_ghosts(f, dec.boundaries());
}

void fill_face_ghosts(Array3& f, int c, FluidDecomposition& dec) {
  dec.exchange_faces(f, c);
  fill_face_ghosts(f, c, dec.boundaries());
}

void fill_velocity_ghosts(FaceVector& u, FluidDecomposition& dec) {
  for (int c = 0; c < 3; ++c) fill_face_ghosts(u.comp[static_cast<std::size_t>(c)], c, dec);
}

}  // namespace grainflow::fluid
