#pragma once
// The integrator's pass over a range of grains (integrator.hpp): the kick(s) and the drift, the wrap into the
// periodic slab, the displacement since the last list build and the lost-grain test, and optionally the next
// force evaluation's starting sums. The engine runs it on its own (the first kick and drift of a run()) and
// inside the force loop, chunk by chunk, as soon as a chunk's forces are complete (the closing kick of one
// step, then the opening kick and drift of the next, while the chunk's arrays are still in cache).
#include <cstddef>

#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/dem/vec3.hpp"
#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem::force_loop {

struct KickDrift {
  ParticleStore* p = nullptr;
  const double *x0 = nullptr, *y0 = nullptr, *z0 = nullptr;  // positions at the last list build
  TankConfig tank;
  Vec3 gravity;
  double dt = 0.0;

  // Grains [i0, i1): with kClosingKick the previous step's closing kick first (a second identical addition
  // of the same forces), then the kick, the drift and the wrap; max_d2 takes the largest squared
  // displacement since the last build, lost is set when a grain left the domain (NaN counts as lost). With
  // kBodyForces, then F = m g + external, T = 0 for the next evaluation (force_arrays.hpp, body_force).
  template <bool kClosingKick, bool kPeriodic, bool kBodyForces>
  void range(std::size_t i0, std::size_t i1, double& max_d2, unsigned& lost) const;
};

}  // namespace grainflow::dem::force_loop
