// Ghost filling through a FluidDecomposition; see decomposition.hpp.
#include "grainflow/solver/fluid/decomposition.hpp"

#include "grainflow/solver/fluid/boundary.hpp"

namespace grainflow::fluid {

void fill_cell_ghosts(Array3& f, FluidDecomposition& dec) {
  dec.exchange_cells(f);
  fill_cell_ghosts(f, dec.boundaries());
}

void fill_face_ghosts(Array3& f, int c, FluidDecomposition& dec) {
  dec.exchange_faces(f, c);
  fill_face_ghosts(f, c, dec.boundaries());
}

void fill_velocity_ghosts(FaceVector& u, FluidDecomposition& dec) {
  for (int c = 0; c < 3; ++c) fill_face_ghosts(u.comp[static_cast<std::size_t>(c)], c, dec);
}

}  // namespace grainflow::fluid
