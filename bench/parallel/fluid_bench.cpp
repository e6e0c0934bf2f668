// grainflow-bench-parallel-fluid: the whole fluid step (fluid::FluidSolver::step: PISO predictor, two
// correctors with their pressure solves, the VOF/MULES update) on the boxes of an MPI decomposition, for
// comparing R ranks × 1 thread with 1 rank × T threads on the same problem. Prints CSV rows (header first) on
// rank 0:
//   step,grid,ranks,rank_grid,threads,step_s,pressure_iterations
// step_s: the mean wall time of one step over --steps steps (after --warm untimed steps: the column has
// started to fall), the slowest rank's; pressure_iterations: the last step's, both correctors summed. On one
// rank the pressure is solved by fluid::PressureSolver, on more by hypre's PCG + PFMG.
// Usage: mpirun -np R grainflow-bench-parallel-fluid [--grid NXxNYxNZ] [--steps N] [--warm N]
// The problem: a 3-D dam break, the water column a fifth of the tank long and two fifths of its height high
// over the half y < W/2 of its width, in a tank of cubic cells 0.3 m high (walls at x, y and the floor,
// open top), from the hydrostatic pressure; the time step the solver's own (Courant 0.5).
#include <mpi.h>
#include <omp.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"
#include "grainflow/solver/parallel/fluid_transfer.hpp"
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"

namespace fluid = grainflow::fluid;
using Clock = std::chrono::steady_clock;

namespace {

void run(int argc, char** argv) {
  std::array<int, 3> N{120, 40, 60};
  int steps = 10, warm = 5;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string opt = argv[a];
    if (opt == "--grid") {
      if (std::sscanf(argv[a + 1], "%dx%dx%d", &N[0], &N[1], &N[2]) != 3) {
        std::fprintf(stderr, "grainflow-bench-parallel-fluid: --grid NXxNYxNZ\n");
        MPI_Abort(MPI_COMM_WORLD, 2);
      }
    } else if (opt == "--steps") {
      steps = std::atoi(argv[a + 1]);
    } else if (opt == "--warm") {
      warm = std::atoi(argv[a + 1]);
    } else {
      std::fprintf(stderr, "grainflow-bench-parallel-fluid: unknown option %s\n", opt.c_str());
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
  }
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);

  const double h = 0.3 / N[2];
  fluid::FluidConfig cfg;
  cfg.grid = fluid::Grid::box(N, {N[0] * h, N[1] * h, N[2] * h});
  cfg.bc = fluid::Boundaries::closed_box();
  cfg.bc.at(2, 1).kind = fluid::BcKind::kOpen;
  const fluid::FluidConfig whole = fluid::FluidSolver::normalized_config(cfg);
  const grainflow::parallel::CartesianDecomposition cart(
      MPI_COMM_WORLD, N, {false, false, false},
      grainflow::parallel::choose_rank_grid(ranks, N,
                                            grainflow::parallel::MpiFluidDecomposition::kMinCutWidth));
  grainflow::parallel::MpiFluidDecomposition dec(cart, whole.grid, whole.bc);
  fluid::FluidSolver box(cfg, dec);
  {
    // The initial state made on rank 0 as one process would, then scattered.
    const double L = N[0] * h, W = N[1] * h, H = N[2] * h;
    fluid::FluidSolver start(cfg);
    if (rank == 0) {
      start.set_alpha1_indicator(
          [&](double x, double y, double z) { return x < 0.2 * L && y < 0.5 * W && z < 0.4 * H; });
      start.set_hydrostatic_pressure();
    }
    grainflow::parallel::FluidTransfer transfer(cart);
    transfer.scatter(rank == 0 ? &start : nullptr, box);
  }
  for (int s = 0; s < warm; ++s) box.advance();
  MPI_Barrier(MPI_COMM_WORLD);
  const auto t0 = Clock::now();
  int iterations = 0;
  for (int s = 0; s < steps; ++s) {
    const fluid::StepReport r = box.advance();
    iterations = 0;
    for (const auto& p : r.pressure) iterations += p.iterations;
  }
  const double local = std::chrono::duration<double>(Clock::now() - t0).count() / steps;
  double slowest = 0.0;
  MPI_Reduce(&local, &slowest, 1, MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
  if (rank == 0) {
    const grainflow::parallel::RankGrid g = cart.rank_grid();
    std::printf("step,grid,ranks,rank_grid,threads,step_s,pressure_iterations\n");
    std::printf("fluid_step,%dx%dx%d,%d,%dx%d,%d,%.4f,%d\n", N[0], N[1], N[2], ranks, g.px, g.py,
                omp_get_max_threads(), slowest, iterations);
  }
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  run(argc, argv);
  MPI_Finalize();
  return 0;
}
