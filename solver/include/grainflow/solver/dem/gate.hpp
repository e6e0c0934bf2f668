#pragma once
// The gate: a rigid plate occupying face_x <= x <= face_x + thickness, for all y, from its lower edge
// z_bottom(t) upward (its top is above the domain). Grains touch its two faces and its lower edge
// (a cylinder edge of zero radius: the contact is with the closest point of the plate's cross-section).
// Lifted at constant speed from t = lift_start, or released instantaneously (removed at t = lift_start).
#include <optional>

#include "grainflow/solver/dem/vec3.hpp"

namespace grainflow::dem {

enum class GateMode {
  absent,   // no gate at all
  closed,   // fixed, lower edge on the floor (filling)
  lifting,  // lower edge at v (t - lift_start) for t > lift_start (paper: 1 m/s)
  instant,  // present until lift_start, then removed at once
};

struct GateConfig {
  GateMode mode = GateMode::absent;
  double face_x = 0.0975;    // x of the face the column rests against (l0), m
  double thickness = 0.002;  // plate thickness, m, > 0
  double lift_speed = 1.0;   // m/s, > 0 for lifting
  double lift_start = 0.0;   // s
};

struct GateContact {
  Vec3 normal;      // unit, gate -> grain centre
  double distance;  // centre-to-plate distance (m)
};

class Gate {
 public:
  Gate() = default;
  explicit Gate(const GateConfig& cfg) : cfg_(cfg) {}
  const GateConfig& config() const { return cfg_; }
  bool present(double t) const;
  double bottom(double t) const;  // z of the lower edge
  Vec3 velocity(double t) const;  // plate velocity (0, 0, v) while lifting
  // Contact of a sphere (centre c, radius r) with the plate at time t, if it overlaps.
  std::optional<GateContact> contact(Vec3 c, double r, double t) const;

 private:
  GateConfig cfg_;
};

}  // namespace grainflow::dem
