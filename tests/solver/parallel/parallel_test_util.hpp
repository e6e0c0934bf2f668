#pragma once
// Helpers of the MPI tests: the global field gathered from every rank's box.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/fluid/cases.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"

namespace grainflow::parallel::testing {

// The grains of `p` in the order of their permanent ids (how DistributedDem gathers them).
inline dem::ParticleStore in_id_order(dem::ParticleStore p) {
  std::vector<std::uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0U);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });
  p.permute(order);
  return p;
}

// The 3-D dam break of the fluid tests on ranks: the Martin & Moyce column (width a, height 2a at the left
// wall) over half the tank's width, in a 0.6 × 0.15 × 0.3 m tank of 24 × 12 × 12 cells (walls at x and the
// floor, open top; y walls or periodic y).
inline fluid::FluidConfig dam_break_box(bool periodic_y) {
  fluid::FluidConfig c;
  c.grid = fluid::Grid::box({24, 12, 12}, {0.6, 0.15, 0.3});
  c.bc = fluid::Boundaries::open_tank();
  if (!periodic_y) c.bc.at(1, 0).kind = c.bc.at(1, 1).kind = fluid::BcKind::kWall;
  return c;
}

// Its initial state: the column's water and the hydrostatic pressure.
inline void initialise_dam_break_box(fluid::FluidSolver& s) {
  constexpr double a = fluid::cases::DamBreak::a;
  s.set_alpha1_indicator([](double x, double y, double z) { return x < a && y < 0.075 && z < 2 * a; });
  s.set_hydrostatic_pressure();
}

// The number of ranks of the run.
inline int world_size() {
  int s = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

// The box [lo, hi) of rank r of the decomposition.
inline void box_of_rank(const CartesianDecomposition& dec, int r, std::array<int, 3>& lo,
                        std::array<int, 3>& hi) {
  int c[2] = {0, 0};
  MPI_Cart_coords(dec.comm(), r, 2, c);
  const std::array<int, 3> N = dec.global_cells();
  const RankGrid g = dec.rank_grid();
  const CellRange rx = owned_range(N[0], g.px, c[0]), ry = owned_range(N[1], g.py, c[1]);
  lo = {rx.lo, ry.lo, 0};
  hi = {rx.hi, ry.hi, N[2]};
}

// Local box values (x-fastest) of every rank assembled into the global x-fastest array, on every rank.
inline std::vector<double> gather_global(const CartesianDecomposition& dec,
                                         const std::vector<double>& local) {
  const int R = dec.ranks();
  std::vector<int> counts(static_cast<std::size_t>(R)), displs(static_cast<std::size_t>(R));
  int total = 0;
  for (int r = 0; r < R; ++r) {
    std::array<int, 3> lo{}, hi{};
    box_of_rank(dec, r, lo, hi);
    counts[static_cast<std::size_t>(r)] = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    displs[static_cast<std::size_t>(r)] = total;
    total += counts[static_cast<std::size_t>(r)];
  }
  std::vector<double> packed(static_cast<std::size_t>(total));
  MPI_Allgatherv(local.data(), static_cast<int>(local.size()), MPI_DOUBLE, packed.data(), counts.data(),
                 displs.data(), MPI_DOUBLE, dec.comm());
  const std::array<int, 3> N = dec.global_cells();
  std::vector<double> global(static_cast<std::size_t>(N[0]) * N[1] * N[2]);
  for (int r = 0; r < R; ++r) {
    std::array<int, 3> lo{}, hi{};
    box_of_rank(dec, r, lo, hi);
    std::size_t p = static_cast<std::size_t>(displs[static_cast<std::size_t>(r)]);
    for (int k = lo[2]; k < hi[2]; ++k)
      for (int j = lo[1]; j < hi[1]; ++j)
        for (int i = lo[0]; i < hi[0]; ++i)
          global[static_cast<std::size_t>(i + N[0] * (j + N[1] * k))] = packed[p++];
  }
  return global;
}

// The part of a global x-fastest array in this rank's box.
inline std::vector<double> local_part(const CartesianDecomposition& dec, const std::vector<double>& global) {
  const std::array<int, 3> N = dec.global_cells(), lo = dec.lo(), hi = dec.hi();
  std::vector<double> local;
  for (int k = lo[2]; k < hi[2]; ++k)
    for (int j = lo[1]; j < hi[1]; ++j)
      for (int i = lo[0]; i < hi[0]; ++i)
        local.push_back(global[static_cast<std::size_t>(i + N[0] * (j + N[1] * k))]);
  return local;
}

}  // namespace grainflow::parallel::testing
