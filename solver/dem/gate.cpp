#include "grainflow/solver/dem/gate.hpp"

#include <algorithm>
#include <cmath>

namespace grainflow::dem {

bool Gate::present(double t) const {
  switch (cfg_.mode) {
    case GateMode::absent:
      return false;
    case GateMode::instant:
      return t < cfg_.lift_start;
    default:
      return true;
  }
}

double Gate::bottom(double t) const {
  if (cfg_.mode != GateMode::lifting || t <= cfg_.lift_start) return 0.0;
  return cfg_.lift_speed * (t - cfg_.lift_start);  // z_b = v (t - t0)
}

Vec3 Gate::velocity(double t) const {
  if (cfg_.mode != GateMode::lifting || t <= cfg_.lift_start) return {};
  return {0.0, 0.0, cfg_.lift_speed};
}

std::optional<GateContact> Gate::contact(Vec3 c, double r, double t) const {
  if (!present(t)) return std::nullopt;
  const double x0 = cfg_.face_x;
  const double x1 = cfg_.face_x + cfg_.thickness;
  const double zb = bottom(t);
  // Closest point of the cross-section {x0 <= x <= x1, z >= zb} to the centre (faces and lower edge).
  const double px = std::clamp(c.x, x0, x1);
  const double pz = std::max(c.z, zb);
  const double dx = c.x - px;
  const double dz = c.z - pz;
  const double d2 = dx * dx + dz * dz;
  if (d2 >= r * r) return std::nullopt;
  if (d2 == 0.0) {
    // Centre inside the plate: push out through the nearer face (should not happen with sane dt).
    const double to0 = c.x - x0;
    const double to1 = x1 - c.x;
    if (to0 < to1) return GateContact{{-1.0, 0.0, 0.0}, -to0};
    return GateContact{{1.0, 0.0, 0.0}, -to1};
  }
  const double d = std::sqrt(d2);
  return GateContact{{dx / d, 0.0, dz / d}, d};
}

}  // namespace grainflow::dem
