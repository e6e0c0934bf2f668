#include "grainflow/solver/coupling/grain_cell_map.hpp"

#include <algorithm>
#include <numbers>
#include <stdexcept>

#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::coupling {

namespace {

constexpr int kCapacity = 64;

// Cells of one axis a sphere overlaps, with its volume fractions; indices wrapped (periodic) or clamped
// (walls), duplicates merged. Returns the number of distinct cells.
int axis_cells(double c, double r, double origin, double h, int n, bool periodic, long* index, double* frac) {
  long first = 0;
  double raw[kCapacity];
  const int count = mapping::sphere_axis_split(c, r, origin, h, first, raw, kCapacity);
  int distinct = 0;
  for (int a = 0; a < count; ++a) {
    long i = first + a;
    if (periodic)
      i = ((i % n) + n) % n;
    else
      i = std::clamp<long>(i, 0, n - 1);
    distinct = add_axis_cell(i, raw[a], index, frac, distinct);
  }
  return distinct;
}

}  // namespace

GrainCellMap map_grains_to_cells(const fluid::Grid& grid, const fluid::Boundaries& bc,
                                 const dem::ParticleStore& grains) {
  GrainCellMap map;
  const std::size_t n = grains.size();
  map.offset.assign(n + 1, 0);
  map.cell.reserve(8 * n);
  map.weight.reserve(8 * n);
  const double* pos[3] = {grains.x.data(), grains.y.data(), grains.z.data()};
  long idx[3][kCapacity];
  double frac[3][kCapacity];
  for (std::size_t p = 0; p < n; ++p) {
    const double r = grains.radius[p];
    int count[3];
    for (int d = 0; d < 3; ++d) {
      const auto du = static_cast<std::size_t>(d);
      count[d] =
          axis_cells(pos[d][p], r, grid.origin[du], grid.h[du], grid.n[du], bc.periodic(d), idx[d], frac[d]);
    }
    for (int c = 0; c < count[2]; ++c)
      for (int b = 0; b < count[1]; ++b)
        for (int a = 0; a < count[0]; ++a) {
          const long flat = idx[0][a] + grid.n[0] * (idx[1][b] + grid.n[1] * idx[2][c]);
          map.cell.push_back(static_cast<std::uint32_t>(flat));
          map.weight.push_back(frac[0][a] * frac[1][b] * frac[2][c]);
        }
    map.offset[p + 1] = static_cast<std::uint32_t>(map.cell.size());
  }
  return map;
}

VoidFractionStats void_fraction_field(const GrainCellMap& map, const dem::ParticleStore& grains,
                                      const fluid::Grid& grid, double alpha_min,
                                      std::vector<double>& alpha_f) {
  if (map.grains() != grains.size())
    throw std::invalid_argument("void_fraction_field: the map was made for another set of grains");
  VoidFractionStats s;
  const double vc = grid.cell_volume();
  std::vector<double> solid(static_cast<std::size_t>(grid.cells()), 0.0);
  for (std::size_t p = 0; p < grains.size(); ++p) {
    const double r = grains.radius[p];
    const double vp = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    s.grain_volume += vp;
    for (std::uint32_t e = map.offset[p]; e < map.offset[p + 1]; ++e)
      solid[map.cell[e]] += vp * map.weight[e];
  }
  alpha_f.resize(solid.size());
  for (std::size_t c = 0; c < solid.size(); ++c) {
    s.mapped_volume += solid[c];
    const double raw = 1.0 - solid[c] / vc;
    s.min_raw = std::min(s.min_raw, raw);
    if (raw < alpha_min) {
      s.clipped_volume += (alpha_min - raw) * vc;
      ++s.clipped_cells;
      alpha_f[c] = alpha_min;
    } else {
      alpha_f[c] = raw;
    }
  }
  return s;
}

}  // namespace grainflow::coupling
