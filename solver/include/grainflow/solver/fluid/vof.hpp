#pragma once
// VOF transport of the water fraction α_1 in the void (paper eq 4), bounded by a MULES/FCT limiter:
//
//   ∂(α_f α_1)/∂t + ∇·(φ α_1) + ∇·(φ_r α_1 (1 − α_1)) = 0,   φ = α_f u·S,  φ_r = c_α |φ| n̂·S/|S|.
//
// φ are the volumetric face fluxes from PISO, which satisfy the volumetric continuity
// Σ_out φ = −V (α_f^{n+1} − α_f^n)/Δt. The low-order (upwind) update is then a convex combination of α_1
// values divided by α_f^{n+1} (for an outflow Courant Σ_out φ Δt/(α_f V) ≤ 1), hence bounded also while α_f
// changes; sub-cycles with α_f interpolated linearly in time keep it so when that Courant exceeds 1.
// The high-order flux (van Leer TVD plus interface compression) is limited with Zalesak's (1979) FCT on the
// conserved quantity α_f α_1, with local bounds from the old and low-order α_1 of the cell and its face
// neighbours clipped to [0, 1]; the limiter is iterated (as MULES does) on the remaining antidiffusive flux.
// Open faces: outflow carries the cell's α_1, inflow brings air (α_1 = 0).
#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/grid.hpp"

namespace grainflow::fluid {

struct VofStats {
  int subcycles = 1;
  double outflow_courant = 0.0;  // max Σ_out φ Δt / (α_f V) before sub-cycling
  double alpha_min = 0.0;        // extrema of α_1 before the final clip to [0, 1]
  double alpha_max = 1.0;
};

// Work arrays of advance_vof, kept between steps (allocated on first use).
struct VofWorkspace {
  Array3 outflow, Q, QL, af0, af1, amax, amin, Rp, Rm, aL;
  FaceVector FL, A, lim;
};

// Advances alpha1 (cell field, ghosts refreshed inside) over dt. phi: volumetric fluxes [m^3/s] on faces.
VofStats advance_vof(const Grid& g, const Boundaries& bc, const FaceVector& phi, const Array3& alpha_f_old,
                     const Array3& alpha_f_new, double dt, double c_alpha, int max_subcycles, Array3& alpha1,
                     VofWorkspace& work);
// The same on one box of a decomposition (decomposition.hpp): phi, alpha_f and alpha1 are the box's fields
// (phi on all its faces, both faces on a kNeighbour side included), the ghosts of alpha1 and of the
// limiter's cell fields come from the halo exchange and the Courant number and the α_1 extrema are maxima
// over all boxes. Every box then computes the values the undecomposed update computes on its cells, bitwise
// (the same arithmetic on the same operands; a maximum does not depend on the order). The overload above is
// this one with a SerialDecomposition.
class FluidDecomposition;
VofStats advance_vof(FluidDecomposition& dec, const FaceVector& phi, const Array3& alpha_f_old,
                     const Array3& alpha_f_new, double dt, double c_alpha, int max_subcycles, Array3& alpha1,
                     VofWorkspace& work);

// Interface normal component n̂·e_d on face P of direction d from α_1 (ghosts filled): normal derivative by
// the two-cell difference, tangential derivatives averaged from the cells on either side.
double face_normal(const Grid& g, const Array3& a, int d, std::array<int, 3> P);

}  // namespace grainflow::fluid
