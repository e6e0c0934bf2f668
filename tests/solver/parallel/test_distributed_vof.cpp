// The VOF/MULES step (fluid::advance_vof) on the boxes of a decomposition reproduces, bitwise, the α_1
// history of an undecomposed FluidSolver run of a 3-D dam break: rank 0 runs the whole-grid solver (the
// reference) and broadcasts each step's fluxes φ, Δt, face velocity and α_1; each rank advances its box's α_1
// with those φ and Δt through MpiFluidDecomposition, and computes the next step's time-step limits
// (fluid::stable_time_step) from its box's face velocity, which must equal the solver's suggest_time_step().
// Cuts along x, along y and (on 4 ranks) 2 × 2; y walls and periodic y (a cut periodic direction has
// kNeighbour sides at both ends).
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <vector>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/cases.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/fluid/time_step.hpp"
#include "grainflow/solver/fluid/vof.hpp"
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"
#include "parallel_test_util.hpp"

namespace fluid = grainflow::fluid;
using grainflow::parallel::CartesianDecomposition;
using grainflow::parallel::MpiFluidDecomposition;
using grainflow::parallel::RankGrid;

namespace {

// To t = 0.75 s (y walls) and 0.82 s (periodic y): the column has collapsed into a layer thinner than half
// a cell (no bottom cell with α_1 >= 0.5 left in the row j = 0).
constexpr int kSteps = 120;

// The reference run: the fluxes and Δt each step used, and the α_1 it produced.
struct History {
  fluid::FluidConfig cfg;
  fluid::Grid grid;  // the solver's (collapsed directions set)
  fluid::Array3 alpha0;
  std::vector<fluid::FaceVector> phi, u;      // φ and the face velocity after each step
  std::vector<fluid::TimeStepLimits> limits;  // the solver's suggest_time_step() after each step
  std::vector<double> dt;
  std::vector<fluid::VofStats> vof;
  std::vector<fluid::Array3> alpha;
};

void broadcast(fluid::Array3& a) {
  MPI_Bcast(a.data(), static_cast<int>(a.raw().size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
}

// Rank 0 runs the solver and broadcasts the history (the other ranks would compute the same, bitwise).
History run_reference(bool periodic_y) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  History h;
  h.cfg = grainflow::parallel::testing::dam_break_box(periodic_y);
  fluid::FluidSolver s(h.cfg);
  grainflow::parallel::testing::initialise_dam_break_box(s);
  h.grid = s.grid();
  h.alpha0 = s.alpha1();
  for (int n = 0; n < kSteps; ++n) {
    fluid::StepReport r;
    if (rank == 0) r = s.advance();
    h.phi.push_back(s.face_flux());
    h.u.push_back(s.face_velocity());
    h.alpha.push_back(s.alpha1());
    for (auto& c : h.phi.back().comp) broadcast(c);
    for (auto& c : h.u.back().comp) broadcast(c);
    fluid::TimeStepLimits l;
    if (rank == 0) l = s.suggest_time_step();
    double lv[6] = {l.courant, l.alpha, l.viscous, l.capillary, l.chosen, l.growth};
    MPI_Bcast(lv, 6, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    h.limits.push_back({lv[0], lv[1], lv[2], lv[3], lv[4], lv[5]});
    broadcast(h.alpha.back());
    double v[5] = {r.dt, static_cast<double>(r.vof.subcycles), r.vof.outflow_courant, r.vof.alpha_min,
                   r.vof.alpha_max};
    MPI_Bcast(v, 5, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    h.dt.push_back(v[0]);
    h.vof.push_back({static_cast<int>(v[1]), v[2], v[3], v[4]});
  }
  return h;
}

const History& reference(bool periodic_y) {
  static const History walls = run_reference(false);
  static const History periodic = run_reference(true);
  return periodic_y ? periodic : walls;
}

// The box's entries (i, j, k) = global (lo + i, lo + j, k) of a global field (a face field: its n + 1 faces
// along the component's direction); ghosts left as they are.
void copy_box(const fluid::Array3& global, const CartesianDecomposition& dec, fluid::Array3& local) {
  std::array<int, 3> m{local.nx(), local.ny(), local.nz()};
  for (int k = 0; k < m[2]; ++k)
    for (int j = 0; j < m[1]; ++j)
      for (int i = 0; i < m[0]; ++i) local(i, j, k) = global(dec.lo()[0] + i, dec.lo()[1] + j, k);
}

void check_cut(bool periodic_y, RankGrid rg) {
  const History& h = reference(periodic_y);
  const CartesianDecomposition dec(MPI_COMM_WORLD, h.grid.n,
                                   {h.cfg.bc.periodic(0), h.cfg.bc.periodic(1), h.cfg.bc.periodic(2)}, rg);
  MpiFluidDecomposition md(dec, h.grid, h.cfg.bc);
  const fluid::Grid& g = md.grid();
  fluid::Array3 alpha = fluid::make_cell_field(g);
  copy_box(h.alpha0, dec, alpha);
  const fluid::Array3 af = fluid::make_cell_field(g, 1.0);  // no particles: α_f = 1, as in the solver
  fluid::FaceVector phi = fluid::make_face_vector(g), u = fluid::make_face_vector(g);
  fluid::VofWorkspace ws;
  long mismatched = 0;
  double max_diff = 0.0;
  for (int n = 0; n < kSteps; ++n) {
    const auto nu = static_cast<std::size_t>(n);
    // Every face of the box, both faces on a cut included (face n_d of the last box along a periodic
    // direction is the solver's face N = face 0, its wrap).
    for (int c = 0; c < 3; ++c)
      copy_box(h.phi[nu].comp[static_cast<std::size_t>(c)], dec, phi.comp[static_cast<std::size_t>(c)]);
    const fluid::VofStats st =
        fluid::advance_vof(md, phi, af, af, h.dt[nu], h.cfg.c_alpha, h.cfg.alpha_subcycles_max, alpha, ws);
    ASSERT_EQ(st.subcycles, h.vof[nu].subcycles) << "step " << n;
    EXPECT_EQ(st.outflow_courant, h.vof[nu].outflow_courant) << "step " << n;
    EXPECT_EQ(st.alpha_min, h.vof[nu].alpha_min) << "step " << n;
    EXPECT_EQ(st.alpha_max, h.vof[nu].alpha_max) << "step " << n;
    // The time-step limits of the next step from the box's velocity (rates: maxima over the boxes).
    for (int c = 0; c < 3; ++c)
      copy_box(h.u[nu].comp[static_cast<std::size_t>(c)], dec, u.comp[static_cast<std::size_t>(c)]);
    const fluid::TimeStepLimits lim = fluid::stable_time_step(h.cfg, md, u, af, h.dt[nu]);
    EXPECT_EQ(lim.courant, h.limits[nu].courant) << "step " << n;
    EXPECT_EQ(lim.alpha, h.limits[nu].alpha) << "step " << n;
    EXPECT_EQ(lim.chosen, h.limits[nu].chosen) << "step " << n;
    for (int k = 0; k < g.n[2]; ++k)
      for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i) {
          const double ref = h.alpha[nu](dec.lo()[0] + i, dec.lo()[1] + j, k);
          if (alpha(i, j, k) != ref) ++mismatched;
          max_diff = std::max(max_diff, std::abs(alpha(i, j, k) - ref));
        }
  }
  EXPECT_EQ(mismatched, 0) << "max |Δα_1| = " << max_diff;
  // The water volume Σ α_1 V over the boxes (rank-ordered sum) against the solver's: the same cells summed
  // in another order, so equal to the rounding of ~N additions (N = 3456 cells: N ε ≈ 4e-13 relative).
  double local = 0.0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) local += alpha(i, j, k);
  const double vol = md.sum(local) * g.cell_volume();
  double ref_vol = 0.0;
  const fluid::Array3& last = h.alpha.back();
  for (int k = 0; k < h.grid.n[2]; ++k)
    for (int j = 0; j < h.grid.n[1]; ++j)
      for (int i = 0; i < h.grid.n[0]; ++i) ref_vol += last(i, j, k);
  ref_vol *= h.grid.cell_volume();
  EXPECT_NEAR(vol, ref_vol, 4e-13 * ref_vol);
}

using grainflow::parallel::testing::world_size;

}  // namespace

TEST(DistributedVof, CutAlongXReproducesTheSolverBitwise) {
  check_cut(false, RankGrid{world_size(), 1});
}

TEST(DistributedVof, CutAlongYReproducesTheSolverBitwise) {
  if (world_size() > 4) GTEST_SKIP() << "12 cells across: at most 4 boxes of 3";
  check_cut(false, RankGrid{1, world_size()});
}

TEST(DistributedVof, CutPeriodicYReproducesTheSolverBitwise) {
  if (world_size() > 4) GTEST_SKIP() << "12 cells across: at most 4 boxes of 3";
  check_cut(true, RankGrid{1, world_size()});
  check_cut(true, RankGrid{world_size(), 1});
}

TEST(DistributedVof, TwoByTwoReproducesTheSolverBitwise) {
  if (world_size() != 4) GTEST_SKIP() << "2 x 2 needs 4 ranks";
  check_cut(false, RankGrid{2, 2});
  check_cut(true, RankGrid{2, 2});
}
