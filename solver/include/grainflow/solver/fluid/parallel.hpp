#pragma once
// Deterministic OpenMP reductions: partial results per z-plane (fixed decomposition, independent of the
// thread count) combined serially in plane order. No floating `reduction` clauses anywhere in the solver.
#include <algorithm>
#include <vector>

namespace grainflow::fluid {

// Loops over fewer cells than this run serially: a parallel region costs more than it saves there, and far
// more when the cores are oversubscribed.
constexpr int kParallelMinCells = 4096;

// Sum over k of plane(k), k in [0, nk); plane(k) must be a pure function of k. `cells`: total work, the
// loop runs in parallel only from kParallelMinCells on.
template <class PlaneFn>
double deterministic_sum(int nk, PlaneFn plane, long cells) {
  std::vector<double> part(static_cast<std::size_t>(nk), 0.0);
#pragma omp parallel for schedule(static) if (cells >= kParallelMinCells)
  for (int k = 0; k < nk; ++k) part[static_cast<std::size_t>(k)] = plane(k);
  double s = 0.0;
  for (double p : part) s += p;
  return s;
}

template <class PlaneFn>
double deterministic_max(int nk, PlaneFn plane, double init, long cells) {
  std::vector<double> part(static_cast<std::size_t>(nk), init);
#pragma omp parallel for schedule(static) if (cells >= kParallelMinCells)
  for (int k = 0; k < nk; ++k) part[static_cast<std::size_t>(k)] = plane(k);
  double s = init;
  for (double p : part) s = std::max(s, p);
  return s;
}

}  // namespace grainflow::fluid
