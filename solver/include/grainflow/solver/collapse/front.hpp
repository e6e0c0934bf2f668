#pragma once
// Fronts of a granular deposit that hold still once the grains do (api/result_format.md "/series/").
//
// The threshold front of diagnostics.hpp (the last 2 d bin whose surface h is at least one grain diameter)
// sits right at the height of a one-grain-thick layer: a grain at such a tip vibrating up and down moves a
// bin across the threshold and the front jumps by a bin, and a thinning tail drops under it and the front
// recedes. Two definitions without that sensitivity:
//
// * The connected-deposit front. Each profile bin i (width w, the slab's width W) holds the grain volume
//   V_i (spheres split exactly along x); its equivalent thickness e_i = V_i / (phi0 w W) is the height of a
//   layer at the packing's phi0 holding that volume (a close monolayer of spheres gives ~0.9 d). Bins with
//   e_i >= d/2 (at least about half a monolayer) are covered. The deposit is the run of covered bins from the
//   back wall on; its front lies between the last of them, k, and the next, where e falls to d/2:
//     x_f = x_k + w (e_k - d/2) / (e_k - e_{k+1}).
//   Isolated grains and sparse clusters ahead of the deposit, behind a bin less than half covered, do not
//   count, and a thinning one-grain tail counts while it covers half the floor. e_i depends only on the
//   grains' x: a grain vibrating in z does not change it, one vibrating in x by its share of the bin.
//   Resolution one bin: at a steep face (the column before release) the interpolation over the bin ahead
//   puts the front up to one bin beyond the face.
// * Mass-based fronts: the x below which a share q (0.99, 0.999) of the grain volume lies, each sphere's
//   volume distributed exactly along x (the cap law of mapping/sphere_volume_split.hpp), solved for x by
//   bisection to 1e-9 of the grains' x range.
//
// Both are computed from the grains at series output times only (O(N) per bisection step and for the bins).
#include <vector>

#include "grainflow/solver/collapse/diagnostics.hpp"

namespace grainflow::collapse {

struct DepositFront {
  double connected_x = 0.0;       // front of the connected deposit, m (0 when the first bin is not covered)
  double x99 = 0.0;               // x below which 99 % of the grain volume lies, m
  double x999 = 0.0;              // the same for 99.9 %, m
  std::vector<double> thickness;  // e_i per profile bin, m
};

// Bins as surface_profile's (profile_bin_width); `settings.phi0` and `slab_width` scale the thickness.
// `reduction`: how the parts of the grains combine (collapse/grain_reduction.hpp); the default, all grains
// given here. The sums are exact: the same bits for any split of the grains.
DepositFront deposit_front(const GrainState& grains, const ProfileSettings& settings,
                           const GrainReduction& reduction = whole_grains());

// The x below which the share q (0 < q < 1) of the grain volume lies (exact sphere caps along x).
double volume_quantile_x(const GrainState& grains, double q,
                         const GrainReduction& reduction = whole_grains());
// The same for several shares at once, one pass over the grains per bisection step (0 for no grains).
std::vector<double> volume_quantiles_x(const GrainState& grains, std::span<const double> q,
                                       const GrainReduction& reduction = whole_grains());

}  // namespace grainflow::collapse
