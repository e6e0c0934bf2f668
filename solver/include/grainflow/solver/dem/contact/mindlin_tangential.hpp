#pragma once
// Tangential part: Mindlin's spring with history and the Coulomb cap, LIGGGHTS `tangential history`
// (src/tangential_model_history.h) with the default surface model (src/surface_model_default.h).
//   vtr = vt + en x w_lever                     (relative velocity of the contact points)
//   shear += vtr dt, projected onto the tangent plane (the history, seen from i)
//   Ft = -(kt shear + gamma_t vtr)              while kt |shear| <= mu |Fn|
//   Ft = -mu |Fn| shear / |shear|, shear rescaled to kt |shear| = mu |Fn|   while sliding (no dashpot)
#include <array>
#include <cmath>
#include <cstddef>
#include <string_view>

#include "grainflow/solver/dem/contact/contact_geometry.hpp"
#include "grainflow/solver/dem/contact/pair_materials.hpp"

namespace grainflow::dem {

// The tangential spring of one contact (LIGGGHTS history values shearx/y/z), seen from the contact's first
// grain; zero means "no contact". 24 B, stored per neighbour-list entry and per wall slot.
struct ShearHistory {
  static constexpr std::size_t kSize = 3;
  double shear[kSize] = {0.0, 0.0, 0.0};  // accumulated tangential displacement (m)

  bool empty() const { return shear[0] == 0.0 && shear[1] == 0.0 && shear[2] == 0.0; }
  void clear() { *this = ShearHistory{}; }
  double* values() { return shear; }
  const double* values() const { return shear; }
  // Value C by a constant index: the form the pair batch's SIMD gathers need (an access through values()
  // does not vectorize).
  template <std::size_t C>
  double value() const {
    return shear[C];
  }
};

struct MindlinTangential {
  enum Constant : unsigned { kFriction };
  static constexpr std::array<std::string_view, 1> kConstants = {"friction"};
  // The per-contact history: the tangential spring (ShearHistory, in the neighbour list and the wall slots).
  using History = ShearHistory;
  static constexpr std::array<std::string_view, History::kSize> kHistory = {"shear_x", "shear_y", "shear_z"};

  static void make_constants(const PairMaterials& m, double* c) { c[kFriction] = m.friction; }

  // The Coulomb test kt |shear| > mu |Fn| on squares (both sides >= 0). Both outcomes are computed and one is
  // selected, without a branch, so that evaluate_pair_batch() runs the law on several contacts at once (SIMD
  // lanes); the selected values are bit for bit those of the branch form. shear_update = false (LIGGGHTS: the
  // setup evaluation before the first step) leaves the spring unchanged.
  [[gnu::always_inline]] static Vec3 force(const double* c, const ContactStiffness& k, double fn, Vec3 en,
                                           Vec3 vtr, double dt, bool shear_update, History& sh) {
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
    const double kt = k.kt;
    const double shrmag2 = s0 * s0 + s1 * s1 + s2 * s2;
    const Vec3 ft_spring{-kt * s0, -kt * s1, -kt * s2};
    const double ft_friction = c[kFriction] * std::fabs(fn);
    const bool sliding = kt * kt * shrmag2 > ft_friction * ft_friction;
    // A zero spring cannot slide (0 > mu^2 Fn^2 is false); the guard keeps the unused lane finite.
    const double ft_shear = kt * std::sqrt(shrmag2);
    const double ratio = ft_friction / (shrmag2 != 0.0 ? ft_shear : 1.0);
    const Vec3 ft_slide = ratio * ft_spring;
    const Vec3 ft_stick = ft_spring - k.gammat * vtr;
    const Vec3 ft{sliding ? ft_slide.x : ft_stick.x, sliding ? ft_slide.y : ft_stick.y,
                  sliding ? ft_slide.z : ft_stick.z};
    // Every candidate is computed before the selection (a select between finished values needs no branch).
    const double s0_slide = -ft_slide.x / kt;
    const double s1_slide = -ft_slide.y / kt;
    const double s2_slide = -ft_slide.z / kt;
    sh.shear[0] = sliding ? s0_slide : s0;
    sh.shear[1] = sliding ? s1_slide : s1;
    sh.shear[2] = sliding ? s2_slide : s2;
    return ft;
  }
};

}  // namespace grainflow::dem
