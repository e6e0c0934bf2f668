#pragma once
// The properties of one contact pair that the parts of a contact law (contact_law.hpp) derive their
// constants from: the two materials mixed as LIGGGHTS mixes them (MODEL_PARAMS::createYeff, createGeff,
// createBetaEff) and the pair's interaction.
#include <cstddef>

namespace grainflow::dem {

// The most constants any composed law uses (normal block + tangential + rolling).
inline constexpr std::size_t kMaxLawConstants = 6;

struct PairMaterials {
  double y_eff = 0.0;             // Y* = 1 / ((1-nu_a^2)/Y_a + (1-nu_b^2)/Y_b)
  double g_eff = 0.0;             // G* = 1 / (2(2-nu_a)(1+nu_a)/Y_a + 2(2-nu_b)(1+nu_b)/Y_b)
  double beta = 0.0;              // beta = ln e / sqrt(ln^2 e + pi^2)   (<= 0; restitution_damping.hpp)
  double friction = 0.0;          // mu
  double rolling_friction = 0.0;  // mu_r
  double characteristic_velocity = 1.0;  // v_c of the linear spring (hooke_normal.hpp), m/s
};

}  // namespace grainflow::dem
