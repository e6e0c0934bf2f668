#pragma once
// The DEM's sub-domains for a run on px x py ranks, and the cuts that keep their work equal as the column
// spreads: a brick of boxes (px slabs along x, the flow; py along y, across the tank; z is never cut), its
// cut planes placed at the weighted quantiles of the grains' positions (the "shift" balance of LAMMPS,
// src/balance.cpp, on the work of each grain rather than its count). A distributed run re-places them at its
// list rebuilds, where grains migrate anyway; between two re-cuts the boxes keep their planes.
//
// Work model: a grain costs one unit plus one per entry of its neighbour-list row (pass 1a's distance test
// runs per entry, the law per touching entry, the integration per grain; grain_work()). Imbalance = max over
// the boxes of their work / the mean work (1 = perfect; a run goes at the pace of its slowest box).
//
// Constraints: every box is at least `min_width` wide (a ghost layer of one neighbour only: the cut-off
// 2 r_max + skin); with `snap` > 0 every cut lies on a multiple of snap from the tank's origin (the fluid
// grid's cell faces, so that the fluid and the grains share the cuts).
#include <cstddef>
#include <vector>

#include "grainflow/solver/dem/neighbor_list.hpp"
#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem {

struct DomainCutOptions {
  int px = 1, py = 1;      // boxes along x and y, >= 1
  double min_width = 0.0;  // the narrowest box [m]
  double snap = 0.0;       // cuts on multiples of this [m]; 0: anywhere
};

// The boxes: x planes 0 = x[0] < x[1] < ... < x[px] = length, y planes likewise over the width. A brick
// shares its y planes between the x slabs; cuts per slab give each x slab its own y planes, placed on that
// slab's work (per_slab_cuts), which the column's shape asks for: deeper behind, thinner at the front, each
// slab's walls and corners packed in their own way.
struct DomainCuts {
  std::vector<double> x, y;
  // Per slab: the y planes of x slab ix (py + 1 each); empty for a brick, whose slabs all take `y`. With
  // them, `y` keeps the brick's planes of the same work (py() counts them).
  std::vector<std::vector<double>> slab_y;
  int px() const { return static_cast<int>(x.size()) - 1; }
  int py() const { return static_cast<int>(y.size()) - 1; }
  bool per_slab() const { return !slab_y.empty(); }
  const std::vector<double>& y_of_slab(int ix) const {
    return slab_y.empty() ? y : slab_y[static_cast<std::size_t>(ix)];
  }
  // Box (ix, iy) of a position, as index ix + px iy; a position outside the tank goes to the nearest box.
  int box_of(double px_pos, double py_pos) const;
};

// Equal cuts (the decomposition before any work is known).
DomainCuts equal_cuts(const TankConfig& tank, const DomainCutOptions& opt);

// Per grain (slot order): 1 + the entries of its row in the half neighbour list.
std::vector<double> grain_work(const NeighborList& nl, std::size_t grains);

// Cuts whose boxes hold equal shares of `work` (slot order, one value per grain of p), within the
// constraints. Deterministic: grains are ordered by position, then by permanent id.
// Throws std::invalid_argument when the tank cannot hold px (py) boxes of min_width.
DomainCuts balanced_cuts(const ParticleStore& p, const std::vector<double>& work, const TankConfig& tank,
                         const DomainCutOptions& opt);

// The work summed over bins along x and along y: the two marginals the cut planes are placed on, which a
// run on ranks adds over its ranks (one MPI_Allreduce of the bins, rather than every grain gathered on
// every rank). Work values that are whole numbers (grain_work) sum exactly in any order, so the sum is the
// same on any rank count.
struct WorkHistograms {
  double bin_x = 0.0, bin_y = 0.0;  // bin widths [m]
  std::vector<double> x, y;         // work per bin, from the tank's origin
};
// Empty bins over the tank, each at most `bin_width` wide (at most 65 536 per axis). Throws
// std::invalid_argument for a bin width that is not positive.
WorkHistograms work_histograms(const TankConfig& tank, double bin_width);
// Adds `work` at (x, y) (outside the tank: the nearest bin).
void add_work(WorkHistograms& h, double x, double y, double work);
// Cuts whose boxes hold equal shares of the histograms' work, within the constraints: each plane where the
// running sum reaches k W / boxes, linear within its bin (balanced_cuts' quantiles to within a bin). Throws
// std::invalid_argument as balanced_cuts.
DomainCuts histogram_cuts(const WorkHistograms& h, const TankConfig& tank, const DomainCutOptions& opt);

// Cuts per slab: the x planes of `brick` (histogram_cuts' cuts of the same work) and, in each x slab ix, its
// own py - 1 y planes at the quantiles of slab_bins[ix], the work of that slab's grains binned along y in
// bins of bin_y from the tank's origin (add_slab_work), constrained as histogram_cuts'. A brick with one box
// along x or y is returned as it is (its slabs cannot differ).
DomainCuts per_slab_cuts(DomainCuts brick, const std::vector<std::vector<double>>& slab_bins, double bin_y,
                         const TankConfig& tank, const DomainCutOptions& opt);
// Adds `work` at (x, y) to the y bins of its x slab under `cuts` (slab_bins: px lists of `h`'s y bins).
void add_slab_work(std::vector<std::vector<double>>& slab_bins, const DomainCuts& cuts,
                   const WorkHistograms& h, double x, double y, double work);

// Work per box under `cuts` (index ix + px iy), and its max / mean.
std::vector<double> box_work(const DomainCuts& cuts, const ParticleStore& p, const std::vector<double>& work);
double imbalance(const std::vector<double>& box_work);

}  // namespace grainflow::dem
