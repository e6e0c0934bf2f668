#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem {

std::vector<PlaneWall> tank_planes(const TankConfig& tank) {
  std::vector<PlaneWall> w;
  if (tank.floor) w.push_back({{0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}});  // floor
  if (tank.end_walls) {
    w.push_back({{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}});           // x = 0
    w.push_back({{tank.length, 0.0, 0.0}, {-1.0, 0.0, 0.0}});  // x = length
  }
  if (!tank.periodic_y) {
    w.push_back({{0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}});          // y = 0
    w.push_back({{0.0, tank.width, 0.0}, {0.0, -1.0, 0.0}});  // y = width
  }
  return w;
}

}  // namespace grainflow::dem
