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
//   - make_pressure_solver(): the solver of the pressure equation assembled on the boxes (coefficients and
//     right-hand side of the box's cells, x-fastest, no ghosts): PressureSolver on one process, a
//     distributed library's solver across processes.
#include <array>
#include <memory>
#include <vector>

#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/grid.hpp"
#include "grainflow/solver/fluid/pressure_solver.hpp"

namespace grainflow::fluid {

// The pressure equation (A p)_P = diag_P p_P − Σ_nb c_nb p_nb of pressure_solver.hpp on the boxes of a
// decomposition: build() takes coeff[2 d + side][cell] of the box's cells, solve() the box's b and x (the
// initial guess in, the solution out). Both are collective across the boxes.
class PressureEquationSolver {
 public:
  virtual ~PressureEquationSolver() = default;
  virtual void build(const std::array<std::vector<double>, 6>& coeff) = 0;
  virtual PressureSolveStats solve(const std::vector<double>& b, std::vector<double>& x, double rel_tol,
                                   int max_iter) = 0;
};

// PressureSolver (multigrid-preconditioned CG) on the whole grid of one process.
class SerialPressureEquationSolver final : public PressureEquationSolver {
 public:
  SerialPressureEquationSolver(const Grid& g, const Boundaries& bc);
  void build(const std::array<std::vector<double>, 6>& coeff) override;
  PressureSolveStats solve(const std::vector<double>& b, std::vector<double>& x, double rel_tol,
                           int max_iter) override;

 private:
  std::array<int, 3> n_;
  std::array<bool, 3> periodic_;
  std::array<double, 3> h_;
  PressureSolver solver_;
};

class FluidDecomposition {
 public:
  virtual ~FluidDecomposition() = default;
  virtual const Grid& grid() const = 0;
  virtual const Boundaries& boundaries() const = 0;
  virtual void exchange_cells(Array3& f) = 0;
  virtual void exchange_faces(Array3& f, int component) = 0;
  virtual double max(double local) = 0;
  virtual double sum(double local) = 0;
  virtual std::unique_ptr<PressureEquationSolver> make_pressure_solver() const = 0;
};

// The whole grid on one process: no neighbours, reductions are the identity. Holds copies of the grid and
// the boundaries.
class SerialDecomposition final : public FluidDecomposition {
 public:
  SerialDecomposition(const Grid& g, const Boundaries& bc) : g_(g), bc_(bc) {}
  const Grid& grid() const override { return g_; }
  const Boundaries& boundaries() const override { return bc_; }
  void exchange_cells(Array3&) override {}
  void exchange_faces(Array3&, int) override {}
  double max(double local) override { return local; }
  double sum(double local) override { return local; }
  std::unique_ptr<PressureEquationSolver> make_pressure_solver() const override {
    return std::make_unique<SerialPressureEquationSolver>(g_, bc_);
  }

 private:
  Grid g_;
  Boundaries bc_;
};

// Every ghost of a cell field: the halo from the neighbours, then the boundary conditions on the other sides.
void fill_cell_ghosts(Array3& f, FluidDecomposition& dec);
// The same for the face field of component c, and for the three components of a velocity.
void fill_face_ghosts(Array3& f, int c, FluidDecomposition& dec);
void fill_velocity_ghosts(FaceVector& u, FluidDecomposition& dec);

}  // namespace grainflow::fluid
