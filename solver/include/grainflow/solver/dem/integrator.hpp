#pragma once
// Velocity Verlet for translation and rotation (as LIGGGHTS fix nve/sphere):
//   v += dt/2 F/m,  w += dt/2 T/I       (kick, before and after the force evaluation)
//   x += dt v                           (drift, between the two kicks)
// Spheres: I = 2/5 m r^2; orientation is not tracked (no shape).
//
// kicked() and drifted() are the one statement of each update: kick() and drift() below and the force
// loop's fused kick/drift (solver/dem/force_loop/kick_drift.cpp) all use them, so every path makes the same
// IEEE operations.
#include <cstddef>

#include "grainflow/solver/dem/particles.hpp"

namespace grainflow::dem {

// v + (dt/2 / m) F, with half_dt_over_m = dt/2 x 1/m (or dt/2 x 1/I for the spin and the torque).
[[gnu::always_inline]] inline double kicked(double v, double half_dt_over_m, double f) {
  return v + half_dt_over_m * f;
}

// x + dt v
[[gnu::always_inline]] inline double drifted(double x, double dt, double v) {
  return x + dt * v;
}

[[gnu::always_inline]] inline void kick(ParticleStore& p, std::size_t i, double half_dt) {
  const double a = half_dt * p.inv_mass[i];
  p.vx[i] = kicked(p.vx[i], a, p.fx[i]);
  p.vy[i] = kicked(p.vy[i], a, p.fy[i]);
  p.vz[i] = kicked(p.vz[i], a, p.fz[i]);
  const double b = half_dt * p.inv_inertia[i];
  p.wx[i] = kicked(p.wx[i], b, p.tx[i]);
  p.wy[i] = kicked(p.wy[i], b, p.ty[i]);
  p.wz[i] = kicked(p.wz[i], b, p.tz[i]);
}

[[gnu::always_inline]] inline void drift(ParticleStore& p, std::size_t i, double dt) {
  p.x[i] = drifted(p.x[i], dt, p.vx[i]);
  p.y[i] = drifted(p.y[i], dt, p.vy[i]);
  p.z[i] = drifted(p.z[i], dt, p.vz[i]);
}

}  // namespace grainflow::dem
