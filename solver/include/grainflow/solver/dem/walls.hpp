#pragma once
// The tank: floor z = 0, end walls x = 0 and x = length, side walls y = 0 and y = width (planes) or a
// periodic slab in y (quasi-2D); open top. Walls use the wall material of the MaterialSet.
#include <vector>

#include "grainflow/solver/dem/vec3.hpp"

namespace grainflow::dem {

struct TankConfig {
  double length = 0.3;     // x extent (m), > 0
  double width = 0.004;    // y extent (m), > 0; the slab period when periodic_y
  double height = 0.1;     // z extent of the tracked region (m): the top is open, but a grain above it
                           // is reported as having left the domain
  bool periodic_y = true;  // periodic slab in y instead of side walls
  bool end_walls = true;   // planes at x = 0 and x = length (false: a grain crossing them is lost)
  bool floor = true;       // plane at z = 0 (false only for tests: a grain below z = 0 is lost)
};

// A half-space boundary: grains live where (p - point).normal >= 0.
struct PlaneWall {
  Vec3 point;
  Vec3 normal;  // unit, pointing into the domain
};

// Planes of the tank in a fixed order: floor (if any), x = 0, x = length, then y = 0, y = width if not
// periodic.
std::vector<PlaneWall> tank_planes(const TankConfig& tank);

// Minimum-image separation in a periodic direction of period `period` (|d| <= period/2 on return).
// Branch-free (in a slab a few grains wide a large share of the pairs straddles the periodic boundary, and a
// branch on it is mispredicted often): the shift is +period, -period or 0, and d - shift is bit for bit
// d - period, d + period or d.
inline double minimum_image(double d, double period) {
  const double half = 0.5 * period;
  const double up = d > half ? period : 0.0;
  const double down = d < -half ? period : 0.0;
  return d - (up - down);
}

}  // namespace grainflow::dem
