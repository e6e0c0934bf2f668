#pragma once
// The packing's quench (pack_column()): every grain that moves against the force on it is stopped.
#include <cstddef>

#include "grainflow/solver/dem/particles.hpp"

namespace grainflow::dem {

// A grain's velocity set to zero where it moves against its total force (F . v < 0), its spin where it turns
// against its total torque (T . w < 0); both from the last force evaluation (Engine::run() ends with the
// closing kick, so v and F are of the same instant). This is the quick-min rule of molecular statics (the
// velocity-projection minimizers of which FIRE is the refined form: Bitzek, Koskinen, Gähler, Moseler &
// Gumbsch 2006, Phys. Rev. Lett. 97, 170201), applied grain by grain: a grain oscillating about its place
// loses its kinetic energy as it passes its equilibrium, a grain falling or rolling under an unbalanced
// force keeps going until it lands. Returns how many grains were stopped (velocity or spin).
std::size_t stop_grains_moving_against_their_force(ParticleStore& p);

}  // namespace grainflow::dem
