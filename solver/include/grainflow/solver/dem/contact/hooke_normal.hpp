#pragma once
// Normal part: the linear spring-dashpot of LIGGGHTS `model hooke` (src/normal_model_hooke.h, tangential
// damping on, the default): a stiffness that does not depend on the overlap, chosen so that a head-on impact
// at the characteristic velocity v_c overlaps as a Hertz contact would,
//   kn = 16/15 sqrt(R*) Y* (15 m* v_c^2 / (16 sqrt(R*) Y*))^(1/5),   kt = kn,
//   gamma_n = gamma_t = sqrt(4 m* kn / (1 + (pi / ln e)^2)) = -2 beta sqrt(m* kn).
// Analytic for a binary impact (any speed): contact time t_c = pi / sqrt(kn/m* - (gamma_n / 2 m*)^2),
// normal restitution e exactly (tests/solver/dem/test_dem_hooke.cpp).
#include <array>
#include <cmath>
#include <string_view>

#include "grainflow/solver/dem/contact/contact_geometry.hpp"
#include "grainflow/solver/dem/contact/pair_materials.hpp"
#include "grainflow/solver/dem/contact/restitution_damping.hpp"

namespace grainflow::dem {

struct HookeNormal {
  static constexpr std::string_view kName = "hooke";
  enum Constant : unsigned { kKnCoef, kMassCoef, kDamping };
  static constexpr std::array<std::string_view, 3> kConstants = {"kn_coef", "mass_coef", "damping_coef"};

  // kn = kn_coef sqrt(R*) (mass_coef m* / sqrt(R*))^(1/5), kn_coef = 16/15 Y*, mass_coef = 15 v_c^2 / (16
  // Y*); gamma = damping_coef sqrt(m* kn), damping_coef = -2 beta.
  static void make_constants(const PairMaterials& m, double* c) {
    c[kKnCoef] = 16.0 / 15.0 * m.y_eff;
    c[kMassCoef] = 15.0 * m.characteristic_velocity * m.characteristic_velocity / (16.0 * m.y_eff);
    c[kDamping] = -2.0 * m.beta;
  }

  [[gnu::always_inline]] static ContactStiffness stiffness(const double* c, const ContactGeometry& g) {
    const double sqrt_reff = std::sqrt(g.reff);
    const double kn = c[kKnCoef] * sqrt_reff * std::pow(c[kMassCoef] * g.meff / sqrt_reff, 0.2);
    const double gamma = c[kDamping] * std::sqrt(g.meff * kn);
    return ContactStiffness{kn, kn, gamma, gamma};
  }
};

}  // namespace grainflow::dem
