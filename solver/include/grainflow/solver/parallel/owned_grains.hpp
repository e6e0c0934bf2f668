#pragma once
// A rank's owned grains as the grain measures see them (collapse::GrainState), copied out of its engine's
// slots: what each rank measures of a series row (collapse/grain_series.hpp with a RankGrainReduction).
#include <vector>

#include "grainflow/solver/collapse/diagnostics.hpp"
#include "grainflow/solver/parallel/distributed_dem.hpp"

namespace grainflow::parallel {

struct OwnedGrains {
  std::vector<double> x, y, z, radius, vx, vy, vz, mass, wx, wy,
      wz;  // the spins empty when the engine has none
  collapse::GrainState state() const { return {x, y, z, radius, vx, vy, vz, mass, wx, wy, wz}; }
};

// Fills `out` with the grains `dem` owns on this rank, in its slot order (the memory reused from one call to
// the next). A rank without an engine owns none.
void copy_owned_grains(const DistributedDem& dem, OwnedGrains& out);

}  // namespace grainflow::parallel
