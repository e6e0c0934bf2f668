#pragma once
// The contact law: LIGGGHTS `pair gran model hertz tangential history` (+ `rolling_friction epsd2`),
// matched term by term against LIGGGHTS-PUBLIC 3.x src/normal_model_hertz.h,
// src/tangential_model_history.h, src/surface_model_default.h and src/rolling_model_epsd2.h.
// A wall is the same law with R* = r_i, m* = m_i (infinite radius and mass of the wall).
//
// Sign conventions (as LIGGGHTS): en points from the partner to particle i, vr = v_i - v_partner,
// vn = vr.en (< 0 while approaching), dn = overlap > 0. The force returned acts on particle i.
//
// Inline header: the inner loop is specialised at compile time on kRolling, no virtual call per contact.
#include <cmath>

#include "grainflow/solver/dem/contact_history.hpp"
#include "grainflow/solver/dem/material.hpp"
#include "grainflow/solver/dem/vec3.hpp"

namespace grainflow::dem {

struct ContactGeometry {
  Vec3 en;        // unit normal, partner -> i
  double deltan;  // overlap (m), > 0
  double reff;    // R* (pair) or r_i (wall)
  double meff;    // m* (pair) or m_i (wall)
  double cri;     // lever arm of i: r_i - dn/2
  Vec3 vr;        // v_i - v_partner (translational)
  Vec3 w_lever;   // cri w_i + crj w_j (pair) or cr w_i (wall): surface-model relative rotation term
  Vec3 w_roll;    // w_i - w_j (pair) or (cr/r) w_i (wall): epsd2 relative rotation
};

struct ContactForce {
  Vec3 force;    // on i (the partner gets -force)
  Vec3 torque;   // on i: -cri (en x Ft) - M_r
  Vec3 en_x_ft;  // en x Ft: the partner's torque is -crj (en x Ft) + M_r (en and Ft both change sign)
  Vec3 rolling;  // M_r (zero without kRolling)
  double fn;     // signed normal force magnitude (tensile < 0 allowed, as LIGGGHTS limitForce off)
};

// One evaluation of the law; updates the history in place: the tangential spring `sh` and, when kRolling,
// the rolling torque `*rh` (not touched, and may be null, otherwise). shear_update = false (LIGGGHTS: the
// setup force evaluation before the first step) leaves the tangential spring unchanged.
// limit_force clamps a tensile Fn to 0 (LIGGGHTS `limitForce on`; default off).
// Always inlined: evaluate_pair_batch() needs the body in its loop to turn it into SIMD lanes.
template <bool kRolling>
[[gnu::always_inline]] inline ContactForce hertz_history(const PairConstants& pc, const ContactGeometry& g,
                                                         double dt, bool limit_force, bool shear_update,
                                                         ShearHistory& sh, [[maybe_unused]] RollHistory* rh) {
  const Vec3 en = g.en;
  // normal_model_hertz.h: sqrtval = sqrt(R* dn)
  const double sqrtval = std::sqrt(g.reff * g.deltan);
  // kn = 4/3 Y* sqrt(R* dn);  kt = 8 G* sqrt(R* dn)   (Hertz; Mindlin; LIGGGHTS normal_model_hertz.h)
  const double kn = pc.kn_coef * sqrtval;
  const double kt = pc.kt_coef * sqrtval;
  // gamma_n = -2 sqrt(5/6) beta sqrt(Sn m*), Sn = 2 Y* sqrt(R* dn);
  // gamma_t = -2 sqrt(5/6) beta sqrt(St m*), St = 8 G* sqrt(R* dn)   (Tsuji 1992 / LIGGGHTS)
  const double sm = std::sqrt(sqrtval * g.meff);
  const double gamman = pc.gn_coef * sm;
  const double gammat = pc.gt_coef * sm;

  // surface_model_default.h: vn = vr.en, vt = vr - vn en, vtr = vt - (delta x wr) with
  // delta x wr = -(en x (cri w_i + crj w_j)): relative velocity of the contact points.
  const double vn = dot(g.vr, en);
  const Vec3 vt = g.vr - vn * en;
  const Vec3 vtr = vt + cross(en, g.w_lever);

  // Fn = kn dn - gamma_n vn  (normal_model_hertz.h; tensile Fn allowed unless limit_force)
  const double fn_law = kn * g.deltan - gamman * vn;
  const double fn = limit_force && fn_law < 0.0 ? 0.0 : fn_law;

  // tangential_model_history.h: shear += vtr dt, then project onto the tangent plane.
  double s0 = sh.shear[0];
  double s1 = sh.shear[1];
  double s2 = sh.shear[2];
  if (shear_update) {
    s0 += vtr.x * dt;
    s1 += vtr.y * dt;
    s2 += vtr.z * dt;
    const double rsht = s0 * en.x + s1 * en.y + s2 * en.z;
    s0 -= rsht * en.x;
    s1 -= rsht * en.y;
    s2 -= rsht * en.z;
  }
  // Coulomb test kt |shear| > mu |Fn| on squares (both sides >= 0). Both outcomes are computed and one is
  // selected, without a branch, so that evaluate_pair_batch() runs this law on several contacts at once
  // (SIMD lanes); the selected values are bit for bit those of the branch form.
  const double shrmag2 = s0 * s0 + s1 * s1 + s2 * s2;
  const Vec3 ft_spring{-kt * s0, -kt * s1, -kt * s2};
  const double ft_friction = pc.friction * std::fabs(fn);
  const bool sliding = kt * kt * shrmag2 > ft_friction * ft_friction;
  // sliding: |Ft| = mu |Fn|, the spring rescaled so that kt |shear| = mu |Fn| (no dashpot while sliding);
  // a zero spring cannot slide (0 > mu^2 Fn^2 is false), the guard keeps the unused lane finite.
  const double ft_shear = kt * std::sqrt(shrmag2);
  const double ratio = ft_friction / (shrmag2 != 0.0 ? ft_shear : 1.0);
  const Vec3 ft_slide = ratio * ft_spring;
  // sticking: Ft = -(kt shear + gamma_t vtr)
  const Vec3 ft_stick = ft_spring - gammat * vtr;
  const Vec3 ft{sliding ? ft_slide.x : ft_stick.x, sliding ? ft_slide.y : ft_stick.y,
                sliding ? ft_slide.z : ft_stick.z};
  // Every candidate is computed before the selection (a select between finished values needs no branch).
  const double s0_slide = -ft_slide.x / kt;
  const double s1_slide = -ft_slide.y / kt;
  const double s2_slide = -ft_slide.z / kt;
  s0 = sliding ? s0_slide : s0;
  s1 = sliding ? s1_slide : s1;
  s2 = sliding ? s2_slide : s2;
  sh.shear[0] = s0;
  sh.shear[1] = s1;
  sh.shear[2] = s2;

  ContactForce out;
  out.fn = fn;
  out.force = fn * en + ft;
  // torque_i = -cri (en x Ft)
  out.en_x_ft = cross(en, ft);
  out.torque = -g.cri * out.en_x_ft;

  if constexpr (kRolling) {
    // rolling_model_epsd2.h: wr_t = tangential part of w_roll; kr = kt R*^2;
    // M_r = M_r,old + kr dt wr_t, capped at |M_r| <= mu_r R* |Fn|; torque_i -= M_r.
    const double wdn = dot(g.w_roll, en);
    const Vec3 wt = g.w_roll - wdn * en;
    const double kr = kt * g.reff * g.reff;
    Vec3 mr{rh->roll[0] + dt * kr * wt.x, rh->roll[1] + dt * kr * wt.y, rh->roll[2] + dt * kr * wt.z};
    // |M_r| > mmax tested on squares; both outcomes computed, one selected (no branch, as for Coulomb)
    const double mag2 = dot(mr, mr);
    const double mmax = std::fabs(fn) * g.reff * pc.rolling_friction;
    const bool capped = mag2 > mmax * mmax;
    const double scale = mmax / (mag2 != 0.0 ? std::sqrt(mag2) : 1.0);  // used only when capped (mag2 > 0)
    const Vec3 mr_capped = scale * mr;
    mr = Vec3{capped ? mr_capped.x : mr.x, capped ? mr_capped.y : mr.y, capped ? mr_capped.z : mr.z};
    rh->roll[0] = mr.x;
    rh->roll[1] = mr.y;
    rh->roll[2] = mr.z;
    out.rolling = mr;
    out.torque = out.torque - mr;
  }
  return out;
}

}  // namespace grainflow::dem
