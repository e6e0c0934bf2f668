#pragma once
// The default contact law, LIGGGHTS `pair gran model hertz tangential history` (+ `rolling_friction
// epsd2`), as the composition of its parts (contact/contact_law.hpp): Hertz normal spring with the
// restitution dashpot, Mindlin tangential spring with history and Coulomb cap, epsd2 rolling resistance.
// Matched term by term against LIGGGHTS-PUBLIC 3.x src/normal_model_hertz.h, src/tangential_model_history.h,
// src/surface_model_default.h and src/rolling_model_epsd2.h.
#include "grainflow/solver/dem/contact/contact_law.hpp"
#include "grainflow/solver/dem/contact/hertz_normal.hpp"
#include "grainflow/solver/dem/material.hpp"

namespace grainflow::dem {

// One evaluation of the law composed with the normal part `Normal` on the pair constants `pc` (built for
// that model). Updates the tangential spring `sh` and, when kRolling, the rolling torque `*rh`.
template <class Normal, bool kRolling>
[[gnu::always_inline]] inline ContactForce contact_force(const PairConstants& pc, const ContactGeometry& g,
                                                         double dt, bool limit_force, bool shear_update,
                                                         ShearHistory& sh, RollHistory* rh) {
  return ContactLaw<Normal>::template evaluate<kRolling>(pc.law.data(), g, dt, limit_force, shear_update, sh,
                                                         rh);
}

template <bool kRolling>
[[gnu::always_inline]] inline ContactForce hertz_history(const PairConstants& pc, const ContactGeometry& g,
                                                         double dt, bool limit_force, bool shear_update,
                                                         ShearHistory& sh, RollHistory* rh) {
  return contact_force<HertzNormal, kRolling>(pc, g, dt, limit_force, shear_update, sh, rh);
}

}  // namespace grainflow::dem
