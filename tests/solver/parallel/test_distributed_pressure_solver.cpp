// The hypre PCG + PFMG pressure solve on 1–4 ranks against fluid::PressureSolver on the whole grid, for the
// same variable-coefficient problem: Dirichlet top with walls, periodic x and y, the pure-Neumann (singular)
// box, and the quasi-2-D slab (one periodic cell across).
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "grainflow/solver/fluid/pressure_solver.hpp"
#include "grainflow/solver/parallel/distributed_pressure_solver.hpp"
#include "parallel_test_util.hpp"

using grainflow::fluid::PressureSolver;
using grainflow::parallel::CartesianDecomposition;
using grainflow::parallel::DistributedPressureSolver;
using grainflow::parallel::RankGrid;
namespace pt = grainflow::parallel::testing;

namespace {

constexpr double kTol = 1e-10;  // relative residual both solvers are asked for
constexpr int kMaxIter = 500;

struct Problem {
  std::array<int, 3> n;
  std::array<bool, 3> periodic;
  bool dirichlet_top;
};

// Face coefficients of the global grid (PressureSolver::build's layout): the harmonic mean of a cell
// coefficient κ that jumps 1000:1 at mid-height (1/ρ of water below air) and varies by ±50 % along x and y,
// so no two neighbouring faces are alike. A Dirichlet top face gets 2 κ (the half-cell distance).
std::array<std::vector<double>, 6> global_coeffs(const Problem& p) {
  const auto& n = p.n;
  auto kappa = [&](int i, int j, int k) {
    const double base = k < n[2] / 2 ? 1e-3 : 1.0;
    return base * (1.0 + 0.5 * std::sin(0.7 * i + 0.3) * std::cos(1.1 * j + 0.2 * k));
  };
  const int N = n[0] * n[1] * n[2];
  std::array<std::vector<double>, 6> c;
  for (auto& v : c) v.assign(static_cast<std::size_t>(N), 0.0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto m = static_cast<std::size_t>(i + n[0] * (j + n[1] * k));
        for (int f = 0; f < 6; ++f) {
          const auto d = static_cast<std::size_t>(f / 2);
          if (n[d] == 1) continue;  // the collapsed slab direction carries no flux
          std::array<int, 3> q{i, j, k};
          q[d] += (f % 2) ? 1 : -1;
          if (q[d] < 0 || q[d] >= n[d]) {
            if (!p.periodic[d]) {
              if (p.dirichlet_top && f == 5) c[static_cast<std::size_t>(f)][m] = 2.0 * kappa(i, j, k);
              continue;
            }
            q[d] = (q[d] + n[d]) % n[d];
          }
          const double a = kappa(i, j, k), b = kappa(q[0], q[1], q[2]);
          c[static_cast<std::size_t>(f)][m] = 2.0 * a * b / (a + b);
        }
      }
  return c;
}

double norm2(const std::vector<double>& v) {
  double s = 0.0;
  for (double a : v) s += a * a;
  return std::sqrt(s);
}

// The smallest eigenvalue of A (the smallest non-zero one when A is singular: PressureSolver then works on
// zero-mean vectors) by inverse iteration with PressureSolver. It converges from above in 1/λ's sense (each
// iterate's |A⁻¹ y| / |y| grows towards ‖A⁻¹‖), so the returned λ is an upper estimate that is within a few
// per cent after 30 steps on these grids.
double smallest_eigenvalue(PressureSolver& ps, int cells) {
  std::vector<double> y(static_cast<std::size_t>(cells)), z(y.size(), 0.0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  for (auto& v : y) v = U(rng);
  double lambda = 0.0;
  for (int it = 0; it < 30; ++it) {
    if (ps.singular()) {
      double s = 0;
      for (double v : y) s += v;
      for (double& v : y) v -= s / cells;
    }
    const double ny = norm2(y);
    for (double& v : y) v /= ny;
    std::fill(z.begin(), z.end(), 0.0);
    ps.solve(y, z, 1e-12, kMaxIter);
    lambda = 1.0 / norm2(z);
    y = z;
  }
  return lambda;
}

void check_agreement(const Problem& p, RankGrid grid, const char* name) {
  CartesianDecomposition dec(MPI_COMM_WORLD, p.n, p.periodic, grid);
  const int N = p.n[0] * p.n[1] * p.n[2];
  const auto coeff = global_coeffs(p);
  std::vector<double> b(static_cast<std::size_t>(N));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (auto& v : b) v = U(rng);

  // Reference: today's single-process solver on the whole grid (every rank the same).
  PressureSolver ref;
  ref.build(p.n, p.periodic, coeff, {1, 1, 1});
  std::vector<double> x_ref(b.size(), 0.0);
  const auto st_ref = ref.solve(b, x_ref, kTol, kMaxIter);
  ASSERT_TRUE(st_ref.converged);

  // hypre on this rank's box.
  std::array<std::vector<double>, 6> local_coeff;
  for (int f = 0; f < 6; ++f)
    local_coeff[static_cast<std::size_t>(f)] = pt::local_part(dec, coeff[static_cast<std::size_t>(f)]);
  DistributedPressureSolver dps(dec);
  dps.build(local_coeff);
  EXPECT_EQ(dps.singular(), ref.singular());
  std::vector<double> x_local;
  const auto st = dps.solve(pt::local_part(dec, b), x_local, kTol, kMaxIter);
  EXPECT_TRUE(st.converged);
  const std::vector<double> x = pt::gather_global(dec, x_local);

  // The hypre solution's residual in PressureSolver's own operator (an independent implementation of A):
  // it is small only if hypre solved this very system.
  std::vector<double> bc = b;
  if (ref.singular()) {
    double s = 0;
    for (double v : bc) s += v;
    for (double& v : bc) v -= s / N;
  }
  std::vector<double> r(b.size()), r_ref(b.size());
  ref.residual(bc, x, r);
  ref.residual(bc, x_ref, r_ref);
  const double rel_h = norm2(r) / norm2(bc), rel_ref = norm2(r_ref) / norm2(bc);
  // PCG stops on its recursively updated residual; the true one (reported in st) may exceed the tolerance by
  // rounding only, far below a factor 2.
  EXPECT_LE(rel_h, 2 * kTol) << name;
  EXPECT_NEAR(st.relative_residual, rel_h, 0.1 * rel_h + 1e-14) << name;  // same quantity, two operators

  // Both solutions are within |r| / λ_min of the exact one (|x − x*| = |A⁻¹ r| <= |r| / λ_min), so they
  // differ by at most (|r_h| + |r_ref|) / λ_min; a factor 2 covers the λ_min estimate (an upper estimate).
  double lambda_min = 0.0;
  if (dec.rank() == 0) lambda_min = smallest_eigenvalue(ref, N);
  MPI_Bcast(&lambda_min, 1, MPI_DOUBLE, 0, dec.comm());
  std::vector<double> diff(b.size());
  for (std::size_t m = 0; m < b.size(); ++m) diff[m] = x[m] - x_ref[m];
  const double bound = (norm2(r) + norm2(r_ref)) / lambda_min;
  EXPECT_LE(norm2(diff), 2 * bound) << name;
  if (dec.rank() == 0)
    std::printf(
        "%s: %d ranks (%d x %d): hypre %d iterations, rel. residual %.2e; PressureSolver %d, %.2e; "
        "|x_h - x_ref| = %.2e (|x_ref| = %.2e, bound %.2e, lambda_min %.3e)\n",
        name, dec.ranks(), dec.rank_grid().px, dec.rank_grid().py, st.iterations, rel_h, st_ref.iterations,
        rel_ref, norm2(diff), norm2(x_ref), bound, lambda_min);
}

using grainflow::parallel::testing::world_size;

// This rank's part of each of the six face-coefficient fields.
std::array<std::vector<double>, 6> local_coeffs(const CartesianDecomposition& dec,
                                                const std::array<std::vector<double>, 6>& coeff) {
  std::array<std::vector<double>, 6> lc;
  for (std::size_t f = 0; f < 6; ++f) lc[f] = pt::local_part(dec, coeff[f]);
  return lc;
}

}  // namespace

TEST(DistributedPressureSolver, DirichletTopWallsAgreesWithPressureSolver) {
  check_agreement({{24, 12, 16}, {false, false, false}, true}, {0, 0}, "dirichlet-walls");
}

TEST(DistributedPressureSolver, PeriodicXYAgreesWithPressureSolver) {
  check_agreement({{24, 12, 16}, {true, true, false}, true}, {0, 0}, "periodic-xy");
}

TEST(DistributedPressureSolver, PureNeumannAgreesWithPressureSolver) {
  check_agreement({{24, 12, 16}, {false, true, false}, false}, {0, 0}, "pure-neumann");
}

TEST(DistributedPressureSolver, QuasiTwoDimensionalSlabAgreesWithPressureSolver) {
  check_agreement({{48, 1, 24}, {false, true, false}, true}, {0, 0}, "slab");
}

TEST(DistributedPressureSolver, CutAlongYAgreesWithPressureSolver) {
  // The automatic grid cuts x for these shapes; this forces cuts across y (and both on 4 ranks).
  const int R = world_size();
  const RankGrid g = R == 4 ? RankGrid{2, 2} : RankGrid{1, R};
  check_agreement({{24, 12, 16}, {true, true, false}, true}, g, "cut-y-periodic");
  check_agreement({{24, 12, 16}, {false, false, false}, false}, g, "cut-y-neumann");
}

TEST(DistributedPressureSolver, RepeatedSolveIsBitwiseIdentical) {
  const Problem p{{24, 12, 16}, {false, true, false}, true};
  CartesianDecomposition dec(MPI_COMM_WORLD, p.n, p.periodic);
  const auto coeff = global_coeffs(p);
  const std::array<std::vector<double>, 6> lc = local_coeffs(dec, coeff);
  std::vector<double> b(coeff[0].size());
  for (std::size_t m = 0; m < b.size(); ++m) b[m] = std::sin(0.01 * static_cast<double>(m));
  const auto bl = pt::local_part(dec, b);
  DistributedPressureSolver a(dec);
  a.build(lc);
  std::vector<double> x1, x2;
  a.solve(bl, x1, kTol, kMaxIter);
  a.build(lc);  // a rebuild (every time step in a run) must not change the answer either
  a.solve(bl, x2, kTol, kMaxIter);
  EXPECT_EQ(x1, x2);
}

TEST(DistributedPressureSolver, ReportsAnUnconvergedSolveAndRestartsFromItsGuess) {
  const Problem p{{24, 12, 16}, {false, true, false}, true};
  CartesianDecomposition dec(MPI_COMM_WORLD, p.n, p.periodic);
  const auto coeff = global_coeffs(p);
  const std::array<std::vector<double>, 6> lc = local_coeffs(dec, coeff);
  std::vector<double> b(coeff[0].size());
  for (std::size_t m = 0; m < b.size(); ++m) b[m] = std::cos(0.03 * static_cast<double>(m));
  const auto bl = pt::local_part(dec, b);
  DistributedPressureSolver s(dec);
  s.build(lc);
  std::vector<double> x;
  const auto cut_short = s.solve(bl, x, kTol, 2);  // 13–16 iterations are needed here (see above)
  EXPECT_FALSE(cut_short.converged);
  EXPECT_EQ(cut_short.iterations, 2);
  EXPECT_GT(cut_short.relative_residual, kTol);
  // Continuing from that x (a run's previous pressure) converges, in fewer iterations than from zero.
  const auto rest = s.solve(bl, x, kTol, kMaxIter);
  std::vector<double> x0;
  const auto from_zero = s.solve(bl, x0, kTol, kMaxIter);
  EXPECT_TRUE(rest.converged);
  EXPECT_LE(rest.relative_residual, kTol * 2);  // true residual; PCG stops on its recursive one
  EXPECT_LT(rest.iterations, from_zero.iterations);
}
