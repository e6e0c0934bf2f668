#pragma once
// Rolling part: the elastic-plastic spring-dashpot rolling resistance without the dashpot, LIGGGHTS
// `rolling_friction epsd2` (src/rolling_model_epsd2.h; Iwashita & Oda 1998, Ai et al. 2011):
//   wr_t = tangential part of w_roll;  kr = kt R*^2
//   M_r = M_r,old + kr dt wr_t, capped at |M_r| <= mu_r R* |Fn|;  torque_i -= M_r.
#include <array>
#include <cmath>
#include <cstddef>
#include <string_view>

#include "grainflow/solver/dem/contact/contact_geometry.hpp"
#include "grainflow/solver/dem/contact/pair_materials.hpp"

namespace grainflow::dem {

// The rolling spring torque of one contact (LIGGGHTS epsd2 history r_torque_old x/y/z), seen from the
// contact's first grain; zero means "no contact". 24 B, kept only once some pair has rolling friction.
struct RollHistory {
  static constexpr std::size_t kSize = 3;
  double roll[kSize] = {0.0, 0.0, 0.0};  // rolling spring torque (N m)

  bool empty() const { return roll[0] == 0.0 && roll[1] == 0.0 && roll[2] == 0.0; }
  void clear() { *this = RollHistory{}; }
  double* values() { return roll; }
  const double* values() const { return roll; }
  // Value C by a constant index: the form the pair batch's SIMD gathers need (an access through values()
  // does not vectorize).
  template <std::size_t C>
  double value() const {
    return roll[C];
  }
};

struct Epsd2Rolling {
  enum Constant : unsigned { kRollingFriction };
  static constexpr std::array<std::string_view, 1> kConstants = {"rolling_friction"};
  // The per-contact history: the rolling spring torque (RollHistory), kept only once some pair has mu_r > 0.
  using History = RollHistory;
  static constexpr std::array<std::string_view, History::kSize> kHistory = {"roll_x", "roll_y", "roll_z"};

  static void make_constants(const PairMaterials& m, double* c) { c[kRollingFriction] = m.rolling_friction; }

  // |M_r| > mmax is tested on squares; both outcomes are computed and one is selected (no branch).
  [[gnu::always_inline]] static Vec3 torque(const double* c, const ContactStiffness& k, double fn,
                                            const ContactGeometry& g, double dt, History& rh) {
    const Vec3 en = g.en;
    const double wdn = dot(g.w_roll, en);
    const Vec3 wt = g.w_roll - wdn * en;
    const double kr = k.kt * g.reff * g.reff;
    Vec3 mr{rh.roll[0] + dt * kr * wt.x, rh.roll[1] + dt * kr * wt.y, rh.roll[2] + dt * kr * wt.z};
    const double mag2 = dot(mr, mr);
    const double mmax = std::fabs(fn) * g.reff * c[kRollingFriction];
    const bool capped = mag2 > mmax * mmax;
    const double scale = mmax / (mag2 != 0.0 ? std::sqrt(mag2) : 1.0);  // used only when capped (mag2 > 0)
    const Vec3 mr_capped = scale * mr;
    mr = Vec3{capped ? mr_capped.x : mr.x, capped ? mr_capped.y : mr.y, capped ? mr_capped.z : mr.z};
    rh.roll[0] = mr.x;
    rh.roll[1] = mr.y;
    rh.roll[2] = mr.z;
    return mr;
  }
};

}  // namespace grainflow::dem
