#include "grainflow/solver/collapse/front.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::collapse {

double volume_quantile_x(const GrainState& g, double q) {
  const std::size_t n = g.x.size();
  if (n == 0) return 0.0;
  double lo = g.x[0] - g.radius[0], hi = g.x[0] + g.radius[0], total = 0.0;
  for (std::size_t p = 0; p < n; ++p) {
    const double r = g.radius[p];
    lo = std::min(lo, g.x[p] - r);
    hi = std::max(hi, g.x[p] + r);
    total += r * r * r;  // volumes up to the common factor 4/3 pi
  }
  // F(x) = sum of r^3 F_cap((x - c)/r) / sum r^3 is continuous and non-decreasing from 0 at lo to 1 at hi.
  const double target = q * total;
  const double tolerance = 1e-9 * (hi - lo);
  while (hi - lo > tolerance) {
    const double mid = 0.5 * (lo + hi);
    double below = 0.0;
    for (std::size_t p = 0; p < n; ++p) {
      const double r = g.radius[p];
      below += r * r * r * mapping::sphere_fraction_below((mid - g.x[p]) / r);
    }
    (below < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

DepositFront deposit_front(const GrainState& g, const ProfileSettings& s) {
  DepositFront f;
  const double w = profile_bin_width(s);
  const auto bins = static_cast<long>(std::lround(s.tank_length / w));
  f.thickness.assign(static_cast<std::size_t>(bins), 0.0);
  constexpr int capacity = 64;
  double fx[capacity];
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    const double r = g.radius[p];
    const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    long i0 = 0;
    const int nx = mapping::sphere_axis_split(g.x[p], r, 0.0, w, i0, fx, capacity);
    for (int a = 0; a < nx; ++a) {
      const long i = std::clamp(i0 + a, 0L, bins - 1);  // a wall overlap stays in the edge bin
      f.thickness[static_cast<std::size_t>(i)] += v * fx[a];
    }
  }
  const double layer = s.phi0 * w * s.slab_width;
  for (double& e : f.thickness) e /= layer;
  const double covered = 0.5 * s.grain_diameter;
  std::size_t k = 0;
  while (k < f.thickness.size() && f.thickness[k] >= covered) ++k;
  if (k > 0) {
    const std::size_t last = k - 1;
    const double e = f.thickness[last], e_next = k < f.thickness.size() ? f.thickness[k] : 0.0;
    f.connected_x = (static_cast<double>(last) + 0.5) * w + w * (e - covered) / (e - e_next);
  }
  f.x99 = volume_quantile_x(g, 0.99);
  f.x999 = volume_quantile_x(g, 0.999);
  return f;
}

}  // namespace grainflow::collapse
