#pragma once
// A contact law composed at compile time from parts (as Lethe and MercuryDPM compose theirs; no virtual call
// per contact): a normal part (hertz_normal.hpp, hooke_normal.hpp: the spring and the dashpot from the
// restitution), the tangential part (mindlin_tangential.hpp: spring with history, Coulomb cap) and the
// rolling part (epsd2_rolling.hpp). Each part declares its pair constants (kConstants) and, where it keeps
// one, its per-contact history (History, kHistory); the law lays the constants out in one block per part
// (PairConstants::law, the pair batch's constant fields, the copy loops), in the order normal, tangential,
// rolling.
//
// Per contact:
//   k = Normal::stiffness(dn, R*, m*)           kn, kt, gamma_n, gamma_t
//   vn = vr.en,  vt = vr - vn en,  vtr = vt + en x w_lever
//   Fn = kn dn - gamma_n vn                      (tensile Fn allowed unless limit_force: LIGGGHTS limitForce)
//   Ft = Tangential::force(...)                  (updates the spring)
//   F_i = Fn en + Ft,  T_i = -cri (en x Ft) - M_r,  M_r = Rolling::torque(...) with kRolling
#include <array>
#include <cstddef>
#include <string_view>

#include "grainflow/solver/dem/contact/contact_geometry.hpp"
#include "grainflow/solver/dem/contact/epsd2_rolling.hpp"
#include "grainflow/solver/dem/contact/mindlin_tangential.hpp"
#include "grainflow/solver/dem/contact/pair_materials.hpp"
#include "grainflow/solver/dem/contact_history.hpp"

namespace grainflow::dem {

template <class Normal>
struct ContactLaw {
  using Tangential = MindlinTangential;
  using Rolling = Epsd2Rolling;
  static constexpr std::size_t kNormalOffset = 0;
  static constexpr std::size_t kTangentialOffset = kNormalOffset + Normal::kConstants.size();
  static constexpr std::size_t kRollingOffset = kTangentialOffset + Tangential::kConstants.size();
  static constexpr std::size_t kConstantCount = kRollingOffset + Rolling::kConstants.size();
  static_assert(kConstantCount <= kMaxLawConstants, "raise kMaxLawConstants (material.hpp)");

  static void make_constants(const PairMaterials& m, double* law) {
    Normal::make_constants(m, law + kNormalOffset);
    Tangential::make_constants(m, law + kTangentialOffset);
    Rolling::make_constants(m, law + kRollingOffset);
  }

  // The names of the law's constants in their order ("hertz.kn_coef", ..., "tangential.friction", ...).
  static std::array<std::string_view, kConstantCount> constant_names() {
    std::array<std::string_view, kConstantCount> out{};
    std::size_t k = 0;
    for (auto n : Normal::kConstants) out[k++] = n;
    for (auto n : Tangential::kConstants) out[k++] = n;
    for (auto n : Rolling::kConstants) out[k++] = n;
    return out;
  }

  // One evaluation; updates the tangential spring `sh` and, when kRolling, the rolling torque `*rh` (not
  // touched, and may be null, otherwise). Always inlined: evaluate_pair_batch() needs the body in its loop to
  // turn it into SIMD lanes.
  template <bool kRolling>
  [[gnu::always_inline]] static ContactForce evaluate(const double* law, const ContactGeometry& g, double dt,
                                                      bool limit_force, bool shear_update, ShearHistory& sh,
                                                      [[maybe_unused]] RollHistory* rh) {
    const Vec3 en = g.en;
    const ContactStiffness k = Normal::stiffness(law + kNormalOffset, g);
    // surface_model_default.h: vn = vr.en, vt = vr - vn en, vtr = vt - (delta x wr) with
    // delta x wr = -(en x (cri w_i + crj w_j)): relative velocity of the contact points.
    const double vn = dot(g.vr, en);
    const Vec3 vt = g.vr - vn * en;
    const Vec3 vtr = vt + cross(en, g.w_lever);
    const double fn_law = k.kn * g.deltan - k.gamman * vn;
    const double fn = limit_force && fn_law < 0.0 ? 0.0 : fn_law;
    const Vec3 ft = Tangential::force(law + kTangentialOffset, k, fn, en, vtr, dt, shear_update, sh);
    ContactForce out;
    out.fn = fn;
    out.force = fn * en + ft;
    out.en_x_ft = cross(en, ft);
    out.torque = -g.cri * out.en_x_ft;
    if constexpr (kRolling) {
      const Vec3 mr = Rolling::torque(law + kRollingOffset, k, fn, g, dt, *rh);
      out.rolling = mr;
      out.torque = out.torque - mr;
    }
    return out;
  }
};

}  // namespace grainflow::dem
