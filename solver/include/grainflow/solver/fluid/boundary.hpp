#pragma once
// Ghost-layer filling for cell fields and MAC face fields from the per-face boundary conditions.
//
// Walls: normal velocity 0 on the wall face, mirrored (odd) ghosts; tangential ghosts 2 U_wall − u_inside so
// that the no-slip condition holds on the wall plane. Open: zero-gradient ghosts (the normal boundary
// velocity itself is an unknown set by the pressure equation). Periodic: wrap-around. Cell scalars get
// zero-gradient ghosts at walls and open faces. Directions are filled in the order x, y, z over the full
// padded extent of the other directions, so edges and corners are filled too. A kNeighbour side (one box of
// a decomposition facing another, decomposition.hpp) is left alone: its ghosts come from the halo exchange.
#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/grid.hpp"

namespace grainflow::fluid {

constexpr int kGhost = 2;  // ghost layers: the TVD stencils reach two cells upwind

Array3 make_cell_field(const Grid& g, double value = 0.0);
FaceVector make_face_vector(const Grid& g);

void fill_cell_ghosts(Array3& f, const Boundaries& bc);
// Component c of the velocity (comp.n(c) = n_c + 1 along c).
void fill_face_ghosts(Array3& f, int c, const Boundaries& bc);
void fill_velocity_ghosts(FaceVector& u, const Boundaries& bc);
// Is face i (0..n) of direction d an unknown of the momentum/pressure system? Walls are fixed; for periodic
// directions face n duplicates face 0; a face on a kNeighbour side is computed by both boxes.
bool face_is_unknown(int d, int i, int n, const Boundaries& bc);

}  // namespace grainflow::fluid
