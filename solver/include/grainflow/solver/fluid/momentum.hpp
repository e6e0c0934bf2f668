#pragma once
// Explicit operators of the momentum equation (paper eq 2) on the MAC grid, evaluated at velocity faces.
//
// Advection (u·∇)u in the flux-minus-divergence form (1/V) Σ_f U_f (q_f − q_P) over the faces of the
// staggered control volume: transport velocities U_f are averages of the neighbouring face velocities, q_f is
// the van Leer TVD upwind-biased face value (second order where smooth, no new extrema). Viscous stress
// ∇·(α_f τ), τ = μ_f (∇u + ∇uᵀ), with α_f μ_f at cell centres for the normal stress and averaged over the
// four cells around an edge for the shear stress; `diag` returns the coefficient of u_P in the viscous
// operator (kept for a future implicit viscous option; PISO treats viscosity explicitly, see
// fluid_solver.hpp). Only unknown faces (see face_is_unknown) are written; the input fields must have their
// ghosts filled.
#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/grid.hpp"

namespace grainflow::fluid {

// ψ(r) of van Leer (1974): (r + |r|) / (1 + |r|).
inline double van_leer(double r) {
  return (r + (r < 0 ? -r : r)) / (1.0 + (r < 0 ? -r : r));
}

// Face value between upwind qU and downwind qD, with qUU the value upwind of qU (TVD, van Leer limiter).
inline double tvd_face(double qUU, double qU, double qD) {
  const double dq = qD - qU;
  if (dq * dq < 1e-300) return qU;
  return qU + 0.5 * van_leer((qU - qUU) / dq) * dq;
}

void advection(const Grid& g, const Boundaries& bc, const FaceVector& u, FaceVector& adv);
void viscous(const Grid& g, const Boundaries& bc, const FaceVector& u, const Array3& alpha_mu,
             FaceVector& visc, FaceVector& diag);

// Calls fn(i, j, k) for every unknown face of component c (OpenMP over k).
template <class Fn>
void for_unknown_faces(const Grid& g, const Boundaries& bc, int c, Fn fn);

}  // namespace grainflow::fluid

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/parallel.hpp"

namespace grainflow::fluid {
template <class Fn>
void for_unknown_faces(const Grid& g, const Boundaries& bc, int c, Fn fn) {
  std::array<int, 3> m = g.n;
  m[static_cast<std::size_t>(c)] += 1;
  const int nc = g.n[static_cast<std::size_t>(c)];
#pragma omp parallel for schedule(static) if (m[0] * m[1] * m[2] >= kParallelMinCells)
  for (int k = 0; k < m[2]; ++k)
    for (int j = 0; j < m[1]; ++j)
      for (int i = 0; i < m[0]; ++i) {
        const int ic = c == 0 ? i : (c == 1 ? j : k);
        if (!face_is_unknown(c, ic, nc, bc)) continue;
        fn(i, j, k);
      }
}
}  // namespace grainflow::fluid
