#pragma once
// Adaptive time step: the smallest of
//   Courant        dt ≤ Co_max / max_cells Σ_d max(|u_d−|, |u_d+|)/h_d
//   VOF outflow    dt ≤ Co_α  / max_cells Σ_out φ / (α_f V)      (keeps the upwind VOF update convex)
//   viscous        dt ≤ f_v / (2 max(ν_1, ν_2) Σ_d 1/h_d²)
//   capillary      dt ≤ f_c sqrt(ρ̄ h_min³ / (2π σ))            (Brackbill, Kothe & Zemach 1992), σ > 0
//   growth         dt ≤ growth · dt_old,  dt ≤ max_dt.
#include "grainflow/solver/fluid/config.hpp"
#include "grainflow/solver/fluid/field.hpp"

namespace grainflow::fluid {

struct TimeStepLimits {
  double courant = 0.0, alpha = 0.0, viscous = 0.0, capillary = 0.0, chosen = 0.0;
  double growth = 0.0;  // max_growth x the last dt (or initial_dt for the first step)
};

// dt_old <= 0 means "first step" (initial_dt is then the growth reference).
TimeStepLimits stable_time_step(const FluidConfig& cfg, const FaceVector& u, const Array3& alpha_f,
                                double dt_old);
// The same on one box of a decomposition (decomposition.hpp): u and alpha_f are the box's fields (u on all
// its faces, alpha_f with its ghosts filled), cfg the whole grid's; the two rates are maxima over all boxes,
// so every box gets the one-process limits, bitwise. The overload above is this one with a
// SerialDecomposition.
class FluidDecomposition;
TimeStepLimits stable_time_step(const FluidConfig& cfg, FluidDecomposition& dec, const FaceVector& u,
                                const Array3& alpha_f, double dt_old);

}  // namespace grainflow::fluid
