#pragma once
// Normal part: Hertz's spring with the viscoelastic dashpot of LIGGGHTS `model hertz`
// (src/normal_model_hertz.h)
//   kn = 4/3 Y* sqrt(R* dn),   kt = 8 G* sqrt(R* dn)                      (Hertz; Mindlin)
//   gamma_n = -2 sqrt(5/6) beta sqrt(Sn m*), Sn = 2 Y* sqrt(R* dn)          (Tsuji et al. 1992)
//   gamma_t = -2 sqrt(5/6) beta sqrt(St m*), St = 8 G* sqrt(R* dn)
// with sqrt(S m*) = sqrt(2 Y*) sqrt(sqrt(R* dn) m*): the per-contact work is two square roots.
#include <array>
#include <cmath>
#include <string_view>

#include "grainflow/solver/dem/contact/contact_geometry.hpp"
#include "grainflow/solver/dem/contact/pair_materials.hpp"
#include "grainflow/solver/dem/contact/restitution_damping.hpp"

namespace grainflow::dem {

struct HertzNormal {
  static constexpr std::string_view kName = "hertz";
  // The pair constants this part declares, in the order of its block of PairConstants::law.
  enum Constant : unsigned { kKn, kKt, kGn, kGt };
  static constexpr std::array<std::string_view, 4> kConstants = {"kn_coef", "kt_coef", "gn_coef", "gt_coef"};

  static void make_constants(const PairMaterials& m, double* c) {
    const double sqrt_five_sixths = std::sqrt(5.0 / 6.0);
    c[kKn] = 4.0 / 3.0 * m.y_eff;
    c[kKt] = 8.0 * m.g_eff;
    // gamma_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* dn) m*) = gn_coef sqrt(sqrt(R* dn) m*)
    c[kGn] = -2.0 * sqrt_five_sixths * m.beta * std::sqrt(2.0 * m.y_eff);
    // gamma_t = -2 sqrt(5/6) beta sqrt(8 G* sqrt(R* dn) m*) = gt_coef sqrt(sqrt(R* dn) m*)
    c[kGt] = -2.0 * sqrt_five_sixths * m.beta * std::sqrt(8.0 * m.g_eff);
  }

  [[gnu::always_inline]] static ContactStiffness stiffness(const double* c, const ContactGeometry& g) {
    // normal_model_hertz.h: sqrtval = sqrt(R* dn)
    const double sqrtval = std::sqrt(g.reff * g.deltan);
    const double sm = std::sqrt(sqrtval * g.meff);
    return ContactStiffness{c[kKn] * sqrtval, c[kKt] * sqrtval, c[kGn] * sm, c[kGt] * sm};
  }
};

}  // namespace grainflow::dem
