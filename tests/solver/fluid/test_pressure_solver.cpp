// Unit tests of the MG-preconditioned CG pressure solver.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grainflow/solver/fluid/pressure_solver.hpp"

using grainflow::fluid::PressureSolver;

namespace {

// Variable-coefficient operator with a density-ratio-like jump (1000:1) and optional Dirichlet top.
std::array<std::vector<double>, 6> make_coeffs(std::array<int, 3> n, bool dirichlet_top,
                                               std::array<bool, 3> per) {
  const int N = n[0] * n[1] * n[2];
  std::array<std::vector<double>, 6> c;
  for (auto& v : c) v.assign(static_cast<std::size_t>(N), 0.0);
  auto coef = [&](int k) { return k < n[2] / 2 ? 1.0 / 1000.0 : 1.0; };  // 1/ρ: water below, air above
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto m = static_cast<std::size_t>(i + n[0] * (j + n[1] * k));
        const std::array<int, 3> p{i, j, k};
        for (int f = 0; f < 6; ++f) {
          const int d = f / 2, s = f % 2;
          const auto du = static_cast<std::size_t>(d);
          const int q = p[du] + (s ? 1 : -1);
          const bool boundary = q < 0 || q >= n[du];
          if (n[du] == 1) continue;
          if (boundary && !per[du]) {
            if (dirichlet_top && d == 2 && s == 1) c[static_cast<std::size_t>(f)][m] = 2.0 * coef(k);
            continue;
          }
          int kk = d == 2 ? q : k;
          if (kk < 0) kk += n[2];
          if (kk >= n[2]) kk -= n[2];
          c[static_cast<std::size_t>(f)][m] = 2.0 / (1.0 / coef(k) + 1.0 / coef(kk));  // harmonic mean
        }
      }
  return c;
}

double solve_case(std::array<int, 3> n, bool dirichlet, std::array<bool, 3> per, int* iters) {
  PressureSolver ps;
  ps.build(n, per, make_coeffs(n, dirichlet, per), {1, 1, 1});
  const int N = n[0] * n[1] * n[2];
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<double> b(static_cast<std::size_t>(N)), x(static_cast<std::size_t>(N), 0.0), r(b.size());
  for (auto& v : b) v = U(rng);
  if (!dirichlet) {
    double s = 0;
    for (double v : b) s += v;
    for (double& v : b) v -= s / N;
  }
  const auto st = ps.solve(b, x, 1e-8, 500);
  EXPECT_TRUE(st.converged);
  ps.residual(b, x, r);
  double rn = 0, bn = 0;
  for (std::size_t m = 0; m < b.size(); ++m) {
    rn += r[m] * r[m];
    bn += b[m] * b[m];
  }
  *iters = st.iterations;
  return std::sqrt(rn / bn);
}

}  // namespace

TEST(FluidPressureSolver, DirichletJumpConverges) {
  int it = 0;
  const double rel = solve_case({210, 1, 105}, true, {false, true, false}, &it);
  std::printf("210x105 Dirichlet top, 1000:1 jump: %d MG-PCG iterations, true relative residual %.2e\n", it,
              rel);
  EXPECT_LE(rel, 1.1e-8);
  EXPECT_LE(it, 60);  // a plain Jacobi-PCG needs several hundred here
}

TEST(FluidPressureSolver, NeumannSingularConverges) {
  int it = 0;
  const double rel = solve_case({33, 1, 47}, false, {false, true, false}, &it);
  std::printf("33x47 pure Neumann: %d iterations, relative residual %.2e\n", it, rel);
  EXPECT_LE(rel, 1.1e-8);
}

TEST(FluidPressureSolver, Periodic3DConverges) {
  int it = 0;
  const double rel = solve_case({15, 12, 16}, true, {true, true, false}, &it);
  std::printf("15x12x16 periodic x,y: %d iterations, relative residual %.2e\n", it, rel);
  EXPECT_LE(rel, 1.1e-8);
}
