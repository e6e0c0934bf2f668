// Ghost filling through a FluidDecomposition; see decomposition.hpp.
#include "grainflow/solver/fluid/decomposition.hpp"

#include "grainflow/solver/fluid/boundary.hpp"

namespace grainflow::fluid {

void fill_cell_ghosts(Array3& f, FluidDecomposition& dec) {
  dec.exchange_cells(f);
  fill_cell_ghosts(f, dec.boundaries());
}

}  // namespace grainflow::fluid
