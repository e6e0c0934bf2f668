#pragma once
// Exact split of a sphere's volume between parallel planes, the building block of the grain-to-grid
// volume mappings (solid fraction diagnostics, and the CFD-DEM void fraction).
//
// The volume of a sphere of radius r below a plane at signed distance s r from its centre is the cap
//   V_cap = pi r^3 (1 + s)^2 (2 - s) / 3,
// so the fraction below the plane is F(s) = (1 + s)^2 (2 - s) / 4 = (2 + 3 s - s^3) / 4 for s in [-1, 1]
// (F = 0 below, 1 above). The fraction between planes a < b is F((b - c)/r) - F((a - c)/r): it is exact,
// continuous in the centre c (a grain crossing a face moves its volume smoothly), and the fractions of a
// tiling of the axis sum to 1 up to rounding.
#include <algorithm>

namespace grainflow::mapping {

inline double sphere_fraction_below(double s) {
  s = std::clamp(s, -1.0, 1.0);
  return (2.0 + 3.0 * s - s * s * s) / 4.0;
}

// Fraction of the sphere (centre c, radius r) between the planes lo < hi of one axis.
inline double sphere_fraction_between(double c, double r, double lo, double hi) {
  return sphere_fraction_below((hi - c) / r) - sphere_fraction_below((lo - c) / r);
}

// The cells [origin + i h, origin + (i+1) h) of a uniform axis that a sphere (c, r) overlaps, with the
// volume fraction of the sphere in each (as the difference of F at consecutive faces, so they telescope
// to exactly F(last face) - F(first face)). Writes at most `capacity` entries; returns the count.
// first_cell may be negative or beyond the axis: the caller wraps (periodic) or accounts it as outside.
inline int sphere_axis_split(double c, double r, double origin, double h, long& first_cell, double* fraction,
                             int capacity) {
  const double lo = (c - r - origin) / h;
  const double hi = (c + r - origin) / h;
  first_cell = static_cast<long>(std::floor(lo));
  const long last_cell = static_cast<long>(std::floor(hi));
  int count = 0;
  double below = 0.0;  // F at the lower face of the current cell (0 at the sphere's bottom)
  for (long cell = first_cell; cell <= last_cell && count < capacity; ++cell) {
    const double upper_face = origin + static_cast<double>(cell + 1) * h;
    const double above = cell == last_cell ? 1.0 : sphere_fraction_below((upper_face - c) / r);
    fraction[count++] = above - below;
    below = above;
  }
  return count;
}

}  // namespace grainflow::mapping
