#pragma once
// Grains to CFD cells: the weights that give the void fraction (paper eq. 1, alpha_f = 1 - sum V_p / V_c),
// spread each grain's drag over the fluid, and average cell fields back to the grain — one kernel for all
// three, so what a grain puts into the fluid and what it reads from it agree.
//
// Kernel: each grain's volume is split over the cells it overlaps as fx_i fy_j fz_k, the product of its
// exact per-axis slab fractions (mapping/sphere_volume_split.hpp). The weights of a grain sum to 1 up to
// rounding, so the mapped solid volume equals the grains' volume (to ~1e-15 relative), and they vary
// continuously as the grain crosses a face (no jump of alpha_f, no jump of the drag source). Periodic
// directions wrap (a single periodic cell — the quasi-2-D slab — takes the whole grain); in a walled
// direction the part of a grain poking through the wall (by its contact overlap) is folded into the
// boundary cell instead of being lost. The map works on anisotropic cells (h_x, h_y, h_z).
#include <cstdint>
#include <vector>

#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/fluid/grid.hpp"

namespace grainflow::coupling {

struct GrainCellMap {
  // Grain slot p owns entries [offset[p], offset[p+1]) of cell (flat interior index i + nx (j + ny k)) and
  // weight (fraction of the grain's volume in that cell).
  std::vector<std::uint32_t> offset;
  std::vector<std::uint32_t> cell;
  std::vector<double> weight;
  std::size_t grains() const { return offset.empty() ? 0 : offset.size() - 1; }
};

GrainCellMap map_grains_to_cells(const fluid::Grid& grid, const fluid::Boundaries& bc,
                                 const dem::ParticleStore& grains);

// One axis of the kernel: adds `fraction` of a grain to cell `cell` in the list of its distinct cells
// (cells[0, count), fractions[0, count)), merging a cell met twice (a periodic wrap, a clamp at a wall).
// Returns the new count.
inline int add_axis_cell(long cell, double fraction, long* cells, double* fractions, int count) {
  int slot = 0;
  while (slot < count && cells[slot] != cell) ++slot;
  if (slot == count) {
    cells[count] = cell;
    fractions[count] = 0.0;
    ++count;
  }
  fractions[slot] += fraction;
  return count;
}

struct VoidFractionStats {
  double grain_volume = 0.0;    // sum of V_p [m^3]
  double mapped_volume = 0.0;   // sum over cells of (1 - alpha_raw) V_c before clipping [m^3]
  double clipped_volume = 0.0;  // solid volume removed by clipping alpha_f to alpha_min [m^3]
  double min_raw = 1.0;         // smallest alpha_f before clipping
  std::size_t clipped_cells = 0;
};

// alpha_f per cell (flat interior index), clipped to [alpha_min, 1].
VoidFractionStats void_fraction_field(const GrainCellMap& map, const dem::ParticleStore& grains,
                                      const fluid::Grid& grid, double alpha_min,
                                      std::vector<double>& alpha_f);

}  // namespace grainflow::coupling
