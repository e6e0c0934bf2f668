// grainflow-bench-parallel: the pressure solve of one time step, today's fluid::PressureSolver (MG-PCG, one
// process, OpenMP threads) against hypre's PFMG-PCG (parallel::DistributedPressureSolver, MPI ranks) on the
// same problem. Prints CSV rows (header first) on rank 0:
//   solver,grid,ranks,threads,build_s,solve_s,iterations,relative_residual
// build_s: one build (matrix assembly and multigrid setup; done every time step in a run); solve_s: the mean
// of --repeats solves from a zero guess; iterations and the true relative residual of the last solve.
// Usage: mpirun -np R grainflow-bench-parallel [--grid NXxNYxNZ] [--repeats N] [--tol T]
// The problem: walls on the sides and the floor, a Dirichlet (open) top, face coefficients the harmonic mean
// of a cell coefficient with a 1000:1 jump at mid-height (1/ρ of water below air) varying by ±50 % in x and
// y, and a fixed pseudo-random right-hand side. PressureSolver runs only in a 1-rank launch.
#include <mpi.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "grainflow/solver/fluid/pressure_solver.hpp"
#include "grainflow/solver/parallel/distributed_pressure_solver.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::array<std::vector<double>, 6> coefficients(std::array<int, 3> n, std::array<int, 3> lo,
                                                std::array<int, 3> hi, std::array<int, 3> N) {
  auto kappa = [&](int i, int j, int k) {
    const double base = k < N[2] / 2 ? 1e-3 : 1.0;
    return base * (1.0 + 0.5 * std::sin(0.7 * i + 0.3) * std::cos(1.1 * j + 0.2 * k));
  };
  std::array<std::vector<double>, 6> c;
  for (auto& v : c) v.assign(static_cast<std::size_t>(n[0]) * n[1] * n[2], 0.0);
  std::size_t m = 0;
  for (int k = lo[2]; k < hi[2]; ++k)
    for (int j = lo[1]; j < hi[1]; ++j)
      for (int i = lo[0]; i < hi[0]; ++i, ++m)
        for (int f = 0; f < 6; ++f) {
          const auto d = static_cast<std::size_t>(f / 2);
          if (N[d] == 1) continue;
          std::array<int, 3> q{i, j, k};
          q[d] += (f % 2) ? 1 : -1;
          if (q[d] < 0 || q[d] >= N[d]) {
            if (f == 5) c[5][m] = 2.0 * kappa(i, j, k);  // the open top: Dirichlet
            continue;
          }
          const double a = kappa(i, j, k), b = kappa(q[0], q[1], q[2]);
          c[static_cast<std::size_t>(f)][m] = 2.0 * a * b / (a + b);
        }
  return c;
}

std::vector<double> rhs(std::array<int, 3> lo, std::array<int, 3> hi, std::array<int, 3> N) {
  // Value of global cell g from a generator seeded per cell: the same field for any decomposition.
  std::vector<double> b;
  for (int k = lo[2]; k < hi[2]; ++k)
    for (int j = lo[1]; j < hi[1]; ++j)
      for (int i = lo[0]; i < hi[0]; ++i) {
        std::mt19937 rng(static_cast<unsigned>(i + N[0] * (j + N[1] * k)));
        b.push_back(std::uniform_real_distribution<double>(-1, 1)(rng));
      }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  std::array<int, 3> N{120, 40, 60};
  int repeats = 5;
  double tol = 1e-8;  // the fluid solver's pressure_tol (docs/fluid.md)
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string opt = argv[a];
    if (opt == "--grid") {
      if (std::sscanf(argv[a + 1], "%dx%dx%d", &N[0], &N[1], &N[2]) != 3) {
        std::fprintf(stderr, "grainflow-bench-parallel: --grid NXxNYxNZ\n");
        MPI_Abort(MPI_COMM_WORLD, 2);
      }
    } else if (opt == "--repeats") {
      repeats = std::atoi(argv[a + 1]);
    } else if (opt == "--tol") {
      tol = std::atof(argv[a + 1]);
    } else {
      std::fprintf(stderr, "grainflow-bench-parallel: unknown option %s\n", opt.c_str());
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
  }
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  const int threads = omp_get_max_threads();
  const std::string grid = std::to_string(N[0]) + "x" + std::to_string(N[1]) + "x" + std::to_string(N[2]);
  const std::array<bool, 3> periodic{false, N[1] == 1, false};  // one cell across: the periodic slab
  if (rank == 0) std::printf("solver,grid,ranks,threads,build_s,solve_s,iterations,relative_residual\n");

  if (ranks == 1) {
    const auto c = coefficients(N, {0, 0, 0}, N, N);
    const auto b = rhs({0, 0, 0}, N, N);
    grainflow::fluid::PressureSolver ps;
    auto t0 = Clock::now();
    ps.build(N, periodic, c, {1, 1, 1});
    const double build_s = seconds_since(t0);
    grainflow::fluid::PressureSolveStats st;
    std::vector<double> x;
    t0 = Clock::now();
    for (int r = 0; r < repeats; ++r) {
      x.assign(b.size(), 0.0);
      st = ps.solve(b, x, tol, 500);
    }
    std::printf("PressureSolver,%s,1,%d,%.4f,%.4f,%d,%.2e\n", grid.c_str(), threads, build_s,
                seconds_since(t0) / repeats, st.iterations, st.relative_residual);
  }

  {
    grainflow::parallel::CartesianDecomposition dec(MPI_COMM_WORLD, N, periodic);
    const auto c = coefficients(dec.local_cells(), dec.lo(), dec.hi(), N);
    const auto b = rhs(dec.lo(), dec.hi(), N);
    grainflow::parallel::DistributedPressureSolver dps(dec);
    MPI_Barrier(MPI_COMM_WORLD);
    auto t0 = Clock::now();
    dps.build(c);
    MPI_Barrier(MPI_COMM_WORLD);
    const double build_s = seconds_since(t0);
    grainflow::fluid::PressureSolveStats st;
    std::vector<double> x;
    t0 = Clock::now();
    for (int r = 0; r < repeats; ++r) {
      x.assign(b.size(), 0.0);
      st = dps.solve(b, x, tol, 500);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    const double solve_s = seconds_since(t0) / repeats;
    if (rank == 0)
      std::printf("hypre-PFMG-PCG,%s,%d,%d,%.4f,%.4f,%d,%.2e\n", grid.c_str(), ranks, threads, build_s,
                  solve_s, st.iterations, st.relative_residual);
  }
  MPI_Finalize();
  return 0;
}
