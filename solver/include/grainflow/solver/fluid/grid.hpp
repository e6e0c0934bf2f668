#pragma once
// Uniform Cartesian grid and per-face boundary conditions of the fluid solver.
//
// Axes: x along the tank, y across (one cell + periodic for the quasi-2-D slab), z up (gravity is a free
// vector, −9.81 e_z by default). Cell (i, j, k) spans [x0 + i dx, x0 + (i+1) dx) × … .
#include <array>
#include <stdexcept>
#include <string>

#include "grainflow/solver/fluid/field.hpp"

namespace grainflow::fluid {

struct Grid {
  std::array<int, 3> n{1, 1, 1};     // cells per direction [-], each >= 1
  std::array<double, 3> h{1, 1, 1};  // cell size per direction [m], > 0
  Vec3 origin{0, 0, 0};              // lower corner [m]
  // Directions stored once (set by FluidSolver for a single periodic cell, the quasi-2-D slab).
  std::array<bool, 3> collapsed{false, false, false};

  // A grid of n cells over the box [origin, origin + length].
  static Grid box(std::array<int, 3> cells, Vec3 length, Vec3 lower = {0, 0, 0}) {
    Grid g;
    g.n = cells;
    g.origin = lower;
    for (int d = 0; d < 3; ++d) {
      const auto du = static_cast<std::size_t>(d);
      if (cells[du] < 1 || !(length[du] > 0)) throw std::invalid_argument("Grid::box: bad cells/length");
      g.h[du] = length[du] / cells[du];
    }
    return g;
  }
  int cells() const { return n[0] * n[1] * n[2]; }
  double cell_volume() const { return h[0] * h[1] * h[2]; }
  // Area of a face normal to d.
  double face_area(int d) const {
    const auto du = static_cast<std::size_t>(d);
    return cell_volume() / h[du];
  }
  double center(int d, int i) const {
    const auto du = static_cast<std::size_t>(d);
    return origin[du] + (i + 0.5) * h[du];
  }
  double face(int d, int i) const {
    const auto du = static_cast<std::size_t>(d);
    return origin[du] + i * h[du];
  }
};

enum class BcKind {
  kWall,      // no-slip wall, zero normal velocity; tangential wall velocity allowed (lid)
  kOpen,      // open atmosphere: static pressure fixed (p = p_atm = 0), fluid may leave, air may enter
  kPeriodic,  // periodic with the opposite face (both faces must say so)
  // The face of one process's box that another box adjoins (decomposition.hpp): its ghosts are the
  // neighbour's cells, filled by the decomposition's halo exchange; the faces on it are computed by both
  // boxes from the same values. Never a face of the global grid.
  kNeighbour,
};

struct FaceBc {
  BcKind kind = BcKind::kWall;
  Vec3 wall_velocity{0, 0, 0};  // tangential velocity of a wall [m/s]; the normal component is ignored
};

// Boundary conditions, indexed face = 2 d + side (side 0 = low, 1 = high): x−, x+, y−, y+, z−, z+.
struct Boundaries {
  std::array<FaceBc, 6> face{};

  const FaceBc& at(int d, int side) const { return face[static_cast<std::size_t>(2 * d + side)]; }
  FaceBc& at(int d, int side) { return face[static_cast<std::size_t>(2 * d + side)]; }
  bool periodic(int d) const { return at(d, 0).kind == BcKind::kPeriodic; }

  // Closed box: walls everywhere.
  static Boundaries closed_box() { return Boundaries{}; }
  // Tank for the quasi-2-D slab: walls at x and the floor, periodic y, open top.
  static Boundaries open_tank() {
    Boundaries b;
    b.at(1, 0).kind = b.at(1, 1).kind = BcKind::kPeriodic;
    b.at(2, 1).kind = BcKind::kOpen;
    return b;
  }
  void validate() const {
    for (int d = 0; d < 3; ++d) {
      if ((at(d, 0).kind == BcKind::kPeriodic) != (at(d, 1).kind == BcKind::kPeriodic))
        throw std::invalid_argument("Boundaries: periodic must be set on both faces of direction " +
                                    std::to_string(d));
    }
  }
};

}  // namespace grainflow::fluid
