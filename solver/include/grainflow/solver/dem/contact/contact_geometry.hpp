#pragma once
// The inputs and outputs of one evaluation of a contact law (contact_law.hpp), pair or wall.
//
// Sign conventions (as LIGGGHTS): en points from the partner to particle i, vr = v_i - v_partner,
// vn = vr.en (< 0 while approaching), dn = overlap > 0. The force returned acts on particle i. A wall is the
// same law with R* = r_i, m* = m_i (infinite radius and mass of the wall).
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
  Vec3 rolling;  // M_r (zero without rolling friction)
  double fn;     // signed normal force magnitude (tensile < 0 allowed, as LIGGGHTS limitForce off)
};

// What a normal part gives the tangential and rolling parts for one contact: the normal and tangential
// stiffnesses and dashpot coefficients at this overlap.
struct ContactStiffness {
  double kn, kt;          // N/m
  double gamman, gammat;  // N s/m
};

}  // namespace grainflow::dem
