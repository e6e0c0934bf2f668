#pragma once
// Solid volume fraction of grains on a uniform Cartesian grid (paper eq. 1: 1 - alpha_f = sum V_p / V_c).
//
// Each grain's volume is split over the cells it overlaps as V fx_i fy_j fz_k, the product of its exact
// per-axis slab fractions (sphere_volume_split.hpp). The split is not the exact sphere-box intersection,
// but it conserves each grain's volume exactly (the per-axis fractions sum to 1), varies continuously as a
// grain crosses a face, and touches at most 2 x 2 x 2 cells when cells are at least one diameter wide.
// y may be periodic (the quasi-2-D slab): volume leaving one side enters the other. Volume outside the grid
// in x or z (a grain poking through a wall by its overlap) is reported, not silently dropped.
#include <cstddef>
#include <span>
#include <vector>

namespace grainflow::mapping {

struct UniformGrid {
  double origin[3] = {0.0, 0.0, 0.0};
  double spacing[3] = {1.0, 1.0, 1.0};  // cell size along x, y, z (box cells; the slab's y may differ)
  long cells[3] = {1, 1, 1};
  bool periodic_y = false;

  std::size_t count() const { return static_cast<std::size_t>(cells[0] * cells[1] * cells[2]); }
  // x fastest, then y, then z.
  std::size_t index(long i, long j, long k) const {
    return static_cast<std::size_t>((k * cells[1] + j) * cells[0] + i);
  }
  double cell_volume() const { return spacing[0] * spacing[1] * spacing[2]; }
};

struct GrainPositions {
  std::span<const double> x, y, z, radius;
};

struct SolidFractionResult {
  std::vector<double> solid_fraction;  // per cell, sum V_p / V_c (may exceed 1 for overlapping grains)
  double mapped_volume = 0.0;          // solid volume that landed in cells, m^3
  double outside_volume = 0.0;  // solid volume outside the grid in x or z (or in y without periodicity)
};

// Serial and in grain order, so the sums are bitwise reproducible.
SolidFractionResult solid_fraction_field(const GrainPositions& grains, const UniformGrid& grid);

}  // namespace grainflow::mapping
