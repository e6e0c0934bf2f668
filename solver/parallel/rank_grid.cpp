// Rank grid choice and the even split of cells; see rank_grid.hpp.
#include "grainflow/solver/parallel/rank_grid.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace grainflow::parallel {

namespace {

// The even split's narrowest box along a direction of n cells over p boxes is floor(n / p) cells wide.
bool fits(RankGrid g, std::array<int, 3> n, int min_width = 1) {
  return (g.px == 1 || g.px * min_width <= n[0]) && (g.py == 1 || g.py * min_width <= n[1]);
}

}  // namespace

RankGrid choose_rank_grid(int ranks, std::array<int, 3> n, int min_width) {
  if (ranks < 1) throw std::invalid_argument("choose_rank_grid: ranks must be >= 1");
  RankGrid best{0, 0};
  long best_cut = std::numeric_limits<long>::max();
  for (int px = ranks; px >= 1; --px) {  // descending px: on equal cut area the first (more x cuts) stays
    if (ranks % px != 0) continue;
    const RankGrid g{px, ranks / px};
    if (!fits(g, n, min_width)) continue;
    const long cut = static_cast<long>(g.px - 1) * n[1] * n[2] + static_cast<long>(g.py - 1) * n[0] * n[2];
    if (cut < best_cut) {
      best_cut = cut;
      best = g;
    }
  }
  if (best.px == 0)
    throw std::invalid_argument("choose_rank_grid: " + std::to_string(ranks) + " ranks do not fit a " +
                                std::to_string(n[0]) + " x " + std::to_string(n[1]) +
                                " cell grid (each rank needs at least " + std::to_string(min_width) +
                                " cell" + (min_width == 1 ? "" : "s") + " along a cut direction)");
  return best;
}

RankGrid checked_rank_grid(RankGrid g, int ranks, std::array<int, 3> n, int min_width) {
  if (g.px < 1 || g.py < 1) throw std::invalid_argument("rank grid: px and py must be >= 1");
  if (g.ranks() != ranks)
    throw std::invalid_argument("rank grid: " + std::to_string(g.px) + " x " + std::to_string(g.py) +
                                " is not the " + std::to_string(ranks) + " ranks of the run");
  if (!fits(g, n, min_width))
    throw std::invalid_argument("rank grid: " + std::to_string(g.px) + " x " + std::to_string(g.py) +
                                " leaves a rank fewer than " + std::to_string(min_width) + " cell" +
                                (min_width == 1 ? "" : "s") + " along a cut of a " + std::to_string(n[0]) +
                                " x " + std::to_string(n[1]) + " cell grid");
  return g;
}

CellRange owned_range(int n, int p, int r) {
  const auto lo = static_cast<long>(r) * n / p, hi = static_cast<long>(r + 1) * n / p;
  return {static_cast<int>(lo), static_cast<int>(hi)};
}

}  // namespace grainflow::parallel
