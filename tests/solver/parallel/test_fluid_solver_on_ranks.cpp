// fluid::FluidSolver on the boxes of a decomposition (MpiFluidDecomposition) against the one-process solver:
// a 3-D dam break (walls and periodic across y; cuts along x, y and 2 × 2) and the quasi-2-D slab of the
// `dam_break` preset (one periodic cell across y, cuts along x). Every rank runs the one-process reference
// (deterministic, the same on all); the boxes start from its initial state scattered by FluidTransfer, step
// by their own time-step choice, and are gathered back for the comparison.
//
// On one rank the box is the whole grid and the one-process pressure solver is kept: bitwise the reference.
// On more ranks the pressure is solved by hypre (PCG + PFMG) to the same relative residual (pressure_tol
// 1e-8) instead of the in-house multigrid CG: the two solutions differ by up to about the tolerance times
// the pressure's scale, and so do the velocities they correct. Tolerances below: see each assertion.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>

#include "grainflow/solver/fluid/cases.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/parallel/fluid_transfer.hpp"
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"
#include "parallel_test_util.hpp"

namespace fluid = grainflow::fluid;
using grainflow::parallel::CartesianDecomposition;
using grainflow::parallel::FluidTransfer;
using grainflow::parallel::MpiFluidDecomposition;
using grainflow::parallel::RankGrid;
using grainflow::parallel::testing::dam_break_box;
using grainflow::parallel::testing::initialise_dam_break_box;
using grainflow::parallel::testing::world_size;

namespace {

constexpr double kEnd = 0.25;  // [s]: the surge has crossed about half the tank (front ≈ 4.3 a)

struct Difference {
  double alpha1 = 0.0;    // max |Δα_1|
  double velocity = 0.0;  // max |Δu| over the faces [m/s]
  double pressure = 0.0;  // max |ΔP_m| [Pa]
  long unequal = 0;       // entries not bitwise equal
};

void compare(const fluid::Array3& a, const fluid::Array3& b, double& max_diff, long& unequal) {
  for (int k = 0; k < a.nz(); ++k)
    for (int j = 0; j < a.ny(); ++j)
      for (int i = 0; i < a.nx(); ++i) {
        const double d = std::abs(a(i, j, k) - b(i, j, k));
        max_diff = std::max(max_diff, d);
        if (a(i, j, k) != b(i, j, k)) ++unequal;
      }
}

Difference difference(const fluid::FluidSolver& x, const fluid::FluidSolver& y) {
  Difference d;
  compare(x.alpha1(), y.alpha1(), d.alpha1, d.unequal);
  compare(x.dynamic_pressure(), y.dynamic_pressure(), d.pressure, d.unequal);
  for (std::size_t c = 0; c < 3; ++c)
    compare(x.face_velocity().comp[c], y.face_velocity().comp[c], d.velocity, d.unequal);
  return d;
}

// Runs the reference and the boxes on rank grid rg to kEnd; checks on rank 0.
void check(const fluid::FluidConfig& cfg, void (*initialise)(fluid::FluidSolver&), RankGrid rg) {
  fluid::FluidSolver reference(cfg);
  initialise(reference);
  const double volume0 = reference.water_volume();
  fluid::FluidSolver start(cfg);  // the boxes' initial state, whole (rank 0's copy is scattered)
  initialise(start);
  const int ref_steps = reference.advance_to(kEnd);

  const fluid::FluidConfig whole = fluid::FluidSolver::normalized_config(cfg);
  const CartesianDecomposition dec(MPI_COMM_WORLD, whole.grid.n,
                                   {whole.bc.periodic(0), whole.bc.periodic(1), whole.bc.periodic(2)}, rg);
  MpiFluidDecomposition md(dec, whole.grid, whole.bc);
  fluid::FluidSolver box(cfg, md);
  FluidTransfer transfer(dec);
  transfer.scatter(&start, box);
  // The scatter and a gather give back the whole state bitwise (interior and, after the fill, the ghosts).
  fluid::FluidSolver round_trip(cfg);
  transfer.gather(box, transfer.is_root() ? &round_trip : nullptr);
  if (transfer.is_root()) {
    const fluid::FluidState a = start.capture_state(), b = round_trip.capture_state();
    EXPECT_EQ(a.alpha1, b.alpha1);
    EXPECT_EQ(a.pressure, b.pressure);
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(a.u[c], b.u[c]) << "component " << c;
  }
  // The initial α_1 are multiples of 1/64 (4^3 sub-samples a cell): their sums are exact in any order.
  EXPECT_EQ(box.water_volume(), volume0);
  const int box_steps = box.advance_to(kEnd);
  const double box_volume = box.water_volume();
  fluid::FluidSolver gathered(cfg);
  transfer.gather(box, transfer.is_root() ? &gathered : nullptr);
  if (!transfer.is_root()) return;

  const Difference d = difference(gathered, reference);
  const double umax = reference.max_speed();
  if (dec.ranks() == 1) {
    EXPECT_EQ(box_steps, ref_steps);
    EXPECT_EQ(d.unequal, 0) << "max |Δu| " << d.velocity << " m/s";
    return;
  }
  // The step counts: each step's dt is the same function of the velocities, which agree to ~1e-8 relative.
  EXPECT_NEAR(box_steps, ref_steps, 1);
  // Volume: MULES conserves Σ α_f α_1 V to rounding, except the final clip of α_1 to [0, 1]. Each pressure
  // solve leaves a continuity residual of up to ~1e-8 of the fluxes; α_1 can overshoot by that much in the
  // interface cells (about a fifth of the water's cells here) and the clip removes it: at most ~1e-8 × 0.2
  // per step, 2e-7 over 60–80 steps, on either side. Measured: 1e-10 (boxes), 1e-11 (reference).
  EXPECT_NEAR(box_volume, volume0, 2e-7 * volume0);
  EXPECT_NEAR(reference.water_volume(), volume0, 2e-7 * volume0);
  // Fields: two pressure solutions each within a relative residual of 1e-8 of the same system differ by
  // about 1e-8 × cond(A) relative in the worst case; in practice the error of CG + multigrid is smooth and of
  // the residual's size. Over ~100 steps of a collapsing column the differences grow with the flow's own
  // sensitivity. The bounds are 1e-5 of the scales (α_1 ∈ [0, 1], u ≤ max speed ~1.4 m/s, P_m ~ ρ g h0 ~
  // 1.1 kPa): an error 1000 times the solver tolerance, far below the dam break's resolution error (the
  // front on 24 cells is within 0.1 a of Martin & Moyce: several percent).
  EXPECT_LT(d.alpha1, 1e-5);
  EXPECT_LT(d.velocity, 1e-5 * umax);
  EXPECT_LT(d.pressure, 1e-5 * 1000.0 * 9.81 * 2 * fluid::cases::DamBreak::a);
  std::printf(
      "[ fluid on %d ranks (%d x %d) ] steps %d / %d, max |d alpha1| %.3g, |du| %.3g m/s, |dP| %.3g Pa, "
      "volume change %.3g (reference %.3g)\n",
      dec.ranks(), rg.px, rg.py, box_steps, ref_steps, d.alpha1, d.velocity, d.pressure,
      box_volume / volume0 - 1.0, reference.water_volume() / volume0 - 1.0);
}

}  // namespace

TEST(FluidSolverOnRanks, DamBreakCutAlongX) {
  check(dam_break_box(false), initialise_dam_break_box, RankGrid{world_size(), 1});
}

TEST(FluidSolverOnRanks, DamBreakCutAlongY) {
  if (world_size() > 4) GTEST_SKIP() << "12 cells across: at most 4 boxes of 3";
  check(dam_break_box(false), initialise_dam_break_box, RankGrid{1, world_size()});
}

TEST(FluidSolverOnRanks, DamBreakPeriodicY) {
  if (world_size() > 4) GTEST_SKIP() << "12 cells across: at most 4 boxes of 3";
  check(dam_break_box(true), initialise_dam_break_box, RankGrid{1, world_size()});
}

TEST(FluidSolverOnRanks, DamBreakTwoByTwo) {
  if (world_size() != 4) GTEST_SKIP() << "2 x 2 needs 4 ranks";
  check(dam_break_box(false), initialise_dam_break_box, RankGrid{2, 2});
}

TEST(FluidSolverOnRanks, QuasiTwoDimensionalSlabCutAlongX) {
  check(fluid::cases::DamBreak::config(48, 24), fluid::cases::DamBreak::initialise,
        RankGrid{world_size(), 1});
}
