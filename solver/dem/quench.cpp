#include "grainflow/solver/dem/quench.hpp"

namespace grainflow::dem {

std::size_t stop_grains_moving_against_their_force(ParticleStore& p) {
  std::size_t stopped = 0;
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static) reduction(+ : stopped)
  for (std::size_t i = 0; i < n; ++i) {
    const double power = p.fx[i] * p.vx[i] + p.fy[i] * p.vy[i] + p.fz[i] * p.vz[i];
    const double spin_power = p.tx[i] * p.wx[i] + p.ty[i] * p.wy[i] + p.tz[i] * p.wz[i];
    if (power < 0.0) p.vx[i] = p.vy[i] = p.vz[i] = 0.0;
    if (spin_power < 0.0) p.wx[i] = p.wy[i] = p.wz[i] = 0.0;
    stopped += (power < 0.0 || spin_power < 0.0) ? 1 : 0;
  }
  return stopped;
}

}  // namespace grainflow::dem
