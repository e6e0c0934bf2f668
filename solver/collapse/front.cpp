#include "grainflow/solver/collapse/front.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::collapse {
namespace {

constexpr std::int64_t kNoUnits = std::numeric_limits<std::int64_t>::min();  // a term out of range

void add_units(ExactSum& sum, std::int64_t units) {
  if (units == kNoUnits)
    ++sum.out_of_range;
  else
    sum.fixed += units;
}

}  // namespace

std::vector<double> volume_quantiles_x(const GrainState& g, std::span<const double> q,
                                       const GrainReduction& reduction) {
  const std::size_t n = g.x.size(), nq = q.size();
  // The grains' x range and the largest radius, over all parts (-lo for the minimum).
  double maxima[3] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                      0.0};
  for (std::size_t p = 0; p < n; ++p) {
    const double r = g.radius[p];
    maxima[0] = std::max(maxima[0], r - g.x[p]);
    maxima[1] = std::max(maxima[1], g.x[p] + r);
    maxima[2] = std::max(maxima[2], r);
  }
  reduction.max(maxima);
  double lo0 = -maxima[0], hi0 = maxima[1];
  std::vector<double> x(nq, 0.0);
  if (!(hi0 >= lo0)) return x;  // no grains in any part

  // Volumes up to the common factor 4/3 pi: r^3, at most the largest grain's. A grain wholly below a
  // bisection point adds its whole r^3 (sphere_fraction_below is 1 there), in units computed once.
  const ExactScale scale(maxima[2] * maxima[2] * maxima[2]);
  std::vector<std::int64_t> whole_units(n);
  ExactSum total;
  for (std::size_t p = 0; p < n; ++p) {
    const double r = g.radius[p];
    if (!scale.to_units(r * r * r, whole_units[p])) whole_units[p] = kNoUnits;
    add_units(total, whole_units[p]);
  }
  reduction.sum({&total, 1});
  const double whole = scale.value(total);

  // F(x) = sum of r^3 F_cap((x - c)/r) / sum r^3 is continuous and non-decreasing from 0 at lo to 1 at hi.
  // Each quantile's bisection, those still open advanced together in one pass over the grains per step.
  std::vector<double> lo(nq, lo0), hi(nq, hi0), mid(nq);
  std::vector<ExactSum> below(nq);
  const double tolerance = 1e-9 * (hi0 - lo0);
  auto open = [&](std::size_t k) { return hi[k] - lo[k] > tolerance; };
  for (;;) {
    bool any = false;
    for (std::size_t k = 0; k < nq; ++k) {
      any = any || open(k);
      mid[k] = 0.5 * (lo[k] + hi[k]);
      below[k] = ExactSum{};
    }
    if (!any) break;
    for (std::size_t k = 0; k < nq; ++k) {
      if (!open(k)) continue;
      for (std::size_t p = 0; p < n; ++p) {
        const double r = g.radius[p];
        const double s = (mid[k] - g.x[p]) / r;
        if (s >= 1.0)
          add_units(below[k], whole_units[p]);  // the same units as r^3 * 1.0
        else if (!(s <= -1.0))                  // wholly above adds 0; a NaN goes on, out of range
          scale.add(below[k], r * r * r * mapping::sphere_fraction_below(s));
      }
    }
    reduction.sum(below);
    for (std::size_t k = 0; k < nq; ++k)
      if (open(k)) (scale.value(below[k]) < q[k] * whole ? lo[k] : hi[k]) = mid[k];
  }
  for (std::size_t k = 0; k < nq; ++k) x[k] = 0.5 * (lo[k] + hi[k]);
  return x;
}

double volume_quantile_x(const GrainState& g, double q, const GrainReduction& reduction) {
  return volume_quantiles_x(g, {&q, 1}, reduction)[0];
}

DepositFront deposit_front(const GrainState& g, const ProfileSettings& s, const GrainReduction& reduction) {
  DepositFront f;
  const double w = profile_bin_width(s);
  const auto bins = static_cast<long>(std::lround(s.tank_length / w));
  double largest = 0.0;  // radius, over all parts
  for (double r : g.radius) largest = std::max(largest, r);
  reduction.max({&largest, 1});
  const ExactScale scale(4.0 / 3.0 * std::numbers::pi * largest * largest * largest);
  std::vector<ExactSum> volume(static_cast<std::size_t>(bins));
  constexpr int capacity = 64;
  double fx[capacity];
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    const double r = g.radius[p];
    const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    long i0 = 0;
    const int nx = mapping::sphere_axis_split(g.x[p], r, 0.0, w, i0, fx, capacity);
    for (int a = 0; a < nx; ++a) {
      const long i = std::clamp(i0 + a, 0L, bins - 1);  // a wall overlap stays in the edge bin
      scale.add(volume[static_cast<std::size_t>(i)], v * fx[a]);
    }
  }
  reduction.sum(volume);
  const double layer = s.phi0 * w * s.slab_width;
  f.thickness.resize(static_cast<std::size_t>(bins));
  for (std::size_t i = 0; i < f.thickness.size(); ++i) f.thickness[i] = scale.value(volume[i]) / layer;
  const double covered = 0.5 * s.grain_diameter;
  std::size_t k = 0;
  while (k < f.thickness.size() && f.thickness[k] >= covered) ++k;
  if (k > 0) {
    const std::size_t last = k - 1;
    const double e = f.thickness[last], e_next = k < f.thickness.size() ? f.thickness[k] : 0.0;
    f.connected_x = (static_cast<double>(last) + 0.5) * w + w * (e - covered) / (e - e_next);
  }
  const double quantiles[2] = {0.99, 0.999};
  const std::vector<double> x = volume_quantiles_x(g, quantiles, reduction);
  f.x99 = x[0];
  f.x999 = x[1];
  return f;
}

}  // namespace grainflow::collapse
