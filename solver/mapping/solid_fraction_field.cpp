#include "grainflow/solver/mapping/solid_fraction_field.hpp"

#include <cmath>
#include <numbers>

#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::mapping {

SolidFractionResult solid_fraction_field(const GrainPositions& g, const UniformGrid& grid) {
  SolidFractionResult out;
  out.solid_fraction.assign(grid.count(), 0.0);
  const double inv_cell_volume = 1.0 / grid.cell_volume();
  constexpr int capacity = 64;  // a grain up to ~60 cells wide; more is rejected by validation long before
  double fx[capacity], fy[capacity], fz[capacity];
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    const double r = g.radius[p];
    const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    long i0 = 0, j0 = 0, k0 = 0;
    const int nx = sphere_axis_split(g.x[p], r, grid.origin[0], grid.spacing[0], i0, fx, capacity);
    const int ny = sphere_axis_split(g.y[p], r, grid.origin[1], grid.spacing[1], j0, fy, capacity);
    const int nz = sphere_axis_split(g.z[p], r, grid.origin[2], grid.spacing[2], k0, fz, capacity);
    for (int c = 0; c < nz; ++c) {
      const long k = k0 + c;
      for (int b = 0; b < ny; ++b) {
        long j = j0 + b;
        if (grid.periodic_y) j = ((j % grid.cells[1]) + grid.cells[1]) % grid.cells[1];
        for (int a = 0; a < nx; ++a) {
          const long i = i0 + a;
          const double part = volume * fx[a] * fy[b] * fz[c];
          if (i < 0 || i >= grid.cells[0] || j < 0 || j >= grid.cells[1] || k < 0 || k >= grid.cells[2]) {
            out.outside_volume += part;
            continue;
          }
          out.solid_fraction[grid.index(i, j, k)] += part * inv_cell_volume;
          out.mapped_volume += part;
        }
      }
    }
  }
  return out;
}

}  // namespace grainflow::mapping
