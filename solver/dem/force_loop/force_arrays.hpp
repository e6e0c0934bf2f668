#pragma once
// The arrays the force loop's passes read and write, as raw pointers into the particle store (structure of
// arrays). The passes copy them into local __restrict pointers: a store through a std::vector, or a char
// store (the touching bytes), would otherwise make GCC reload every vector's data pointer after each entry.
#include <cstddef>
#include <cstdint>

#include "grainflow/solver/dem/pair_batch.hpp"
#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/dem/vec3.hpp"

namespace grainflow::dem::force_loop {

// The sums of one force evaluation: force and torque on every grain.
struct GrainSums {
  double *fx, *fy, *fz, *tx, *ty, *tz;
};

struct ForceLoopArrays {
  GrainArrays grains;          // positions, velocities, spins, radii, masses (read)
  const double *ex, *ey, *ez;  // the held external force (read)
  const std::uint16_t* type;   // material index of each grain
  GrainSums sums;              // written
};

inline ForceLoopArrays force_loop_arrays(ParticleStore& p) {
  return ForceLoopArrays{
      GrainArrays{p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(), p.wx.data(),
                  p.wy.data(), p.wz.data(), p.radius.data(), p.mass.data()},
      p.ex.data(),
      p.ey.data(),
      p.ez.data(),
      p.type.data(),
      GrainSums{p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data()}};
}

// The starting value of every grain's sums in a force evaluation: F_i = m_i g + F_ext,i, T_i = 0. The one
// formula for both places that set it (the force loop's body-force pass and the fused kick/drift that sets
// the next evaluation's start).
[[gnu::always_inline]] inline double body_force(double mass, double g, double external) {
  return mass * g + external;
}

// Body forces of grains [i0, i1).
inline void set_body_forces(const ForceLoopArrays& a, Vec3 g, std::size_t i0, std::size_t i1) {
  for (std::size_t i = i0; i < i1; ++i) {
    a.sums.fx[i] = body_force(a.grains.mass[i], g.x, a.ex[i]);
    a.sums.fy[i] = body_force(a.grains.mass[i], g.y, a.ey[i]);
    a.sums.fz[i] = body_force(a.grains.mass[i], g.z, a.ez[i]);
    a.sums.tx[i] = 0.0;
    a.sums.ty[i] = 0.0;
    a.sums.tz[i] = 0.0;
  }
}

}  // namespace grainflow::dem::force_loop
