// grainflow-bench-parallel-vof: the VOF/MULES step (fluid::advance_vof) on the boxes of an MPI decomposition
// (parallel::MpiFluidDecomposition), for comparing R ranks × 1 thread with 1 rank × T threads on the same
// problem. Prints CSV rows (header first) on rank 0:
//   step,grid,ranks,threads,step_s,subcycles,exchanges_s
// step_s: the mean wall time of one VOF step over --steps steps (after one untimed step), the slowest rank's;
// exchanges_s: the part of it spent in the halo exchanges (mean per step, slowest rank).
// Usage: mpirun -np R grainflow-bench-parallel-vof [--grid NXxNYxNZ] [--steps N]
// The problem: the dam break's water column (width and height a fifth and two fifths of the tank's height)
// against the left wall of a 0.3 m high tank of cubic cells (walls at x, y and the floor, open top), carried
// by the steady solenoidal flow of the stream function ψ = U L sin(π x / L_x) sin(π z / L_z) in the x-z plane
// (U = 1 m/s, face fluxes from differences of ψ, so their divergence vanishes to rounding, and the normal
// flux vanishes on the walls and the top), Δt at a flux Courant number of 0.5, no particles (α_f = 1).
#include <mpi.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <string>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/vof.hpp"
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"

namespace {

namespace fluid = grainflow::fluid;
using Clock = std::chrono::steady_clock;

// A decomposition whose halo exchanges are timed.
class TimedDecomposition final : public fluid::FluidDecomposition {
 public:
  explicit TimedDecomposition(fluid::FluidDecomposition& inner) : inner_(inner) {}
  const fluid::Grid& grid() const override { return inner_.grid(); }
  const fluid::Boundaries& boundaries() const override { return inner_.boundaries(); }
  void exchange_cells(fluid::Array3& f) override {
    const auto t0 = Clock::now();
    inner_.exchange_cells(f);
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  void exchange_faces(fluid::Array3& f, int c) override {
    const auto t0 = Clock::now();
    inner_.exchange_faces(f, c);
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  double max(double v) override { return inner_.max(v); }
  double sum(double v) override { return inner_.sum(v); }
  std::unique_ptr<fluid::PressureEquationSolver> make_pressure_solver() const override {
    return inner_.make_pressure_solver();
  }
  double seconds = 0.0;

 private:
  fluid::FluidDecomposition& inner_;
};

// The benchmark, its MPI objects freed on return (before MPI_Finalize).
void run(int argc, char** argv) {
  std::array<int, 3> N{120, 40, 60};
  int steps = 20;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string opt = argv[a];
    if (opt == "--grid") {
      if (std::sscanf(argv[a + 1], "%dx%dx%d", &N[0], &N[1], &N[2]) != 3) {
        std::fprintf(stderr, "grainflow-bench-parallel-vof: --grid NXxNYxNZ\n");
        MPI_Abort(MPI_COMM_WORLD, 2);
      }
    } else if (opt == "--steps") {
      steps = std::atoi(argv[a + 1]);
    } else {
      std::fprintf(stderr, "grainflow-bench-parallel-vof: unknown option %s\n", opt.c_str());
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
  }
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);

  const double h = 0.3 / N[2];
  const fluid::Grid global = fluid::Grid::box(N, {N[0] * h, N[1] * h, N[2] * h});
  fluid::Boundaries bc = fluid::Boundaries::closed_box();
  bc.at(2, 1).kind = fluid::BcKind::kOpen;
  const grainflow::parallel::CartesianDecomposition cart(MPI_COMM_WORLD, N, {false, false, false});
  grainflow::parallel::MpiFluidDecomposition mpi_dec(cart, global, bc);
  TimedDecomposition dec(mpi_dec);
  const fluid::Grid& g = dec.grid();

  // ψ at the cell corners (x_i, z_k) of the global grid; u = ∂ψ/∂z, w = −∂ψ/∂x.
  const double U = 1.0, Lx = N[0] * h, Lz = N[2] * h, pi = std::numbers::pi;
  auto psi = [&](int gi, int k) {
    return U * Lz / pi * std::sin(pi * gi * h / Lx) * std::sin(pi * k * h / Lz);
  };
  fluid::FaceVector phi = fluid::make_face_vector(g);
  fluid::Array3 alpha = fluid::make_cell_field(g), af = fluid::make_cell_field(g, 1.0);
  const int lo = cart.lo()[0];
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j) {
      for (int i = 0; i <= g.n[0]; ++i) phi.comp[0](i, j, k) = h * (psi(lo + i, k + 1) - psi(lo + i, k));
      for (int i = 0; i < g.n[0]; ++i) {
        const double xc = (lo + i + 0.5) * h, zc = (k + 0.5) * h;
        alpha(i, j, k) = xc < 0.2 * Lz && zc < 0.4 * Lz ? 1.0 : 0.0;
      }
    }
  for (int k = 0; k <= g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) phi.comp[2](i, j, k) = -h * (psi(lo + i + 1, k) - psi(lo + i, k));
  const double dt = 0.5 * h / U;

  fluid::VofWorkspace ws;
  fluid::advance_vof(dec, phi, af, af, dt, 1.0, 8, alpha, ws);  // untimed: allocates the workspace
  dec.seconds = 0.0;
  MPI_Barrier(MPI_COMM_WORLD);
  const auto t0 = Clock::now();
  int subcycles = 0;
  for (int s = 0; s < steps; ++s)
    subcycles = fluid::advance_vof(dec, phi, af, af, dt, 1.0, 8, alpha, ws).subcycles;
  double local[2] = {std::chrono::duration<double>(Clock::now() - t0).count() / steps, dec.seconds / steps};
  double slowest[2] = {0.0, 0.0};
  MPI_Reduce(local, slowest, 2, MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
  if (rank == 0) {
    std::printf("step,grid,ranks,threads,step_s,subcycles,exchanges_s\n");
    std::printf("advance_vof,%dx%dx%d,%d,%d,%.4f,%d,%.4f\n", N[0], N[1], N[2], ranks, omp_get_max_threads(),
                slowest[0], subcycles, slowest[1]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  run(argc, argv);
  MPI_Finalize();
  return 0;
}
