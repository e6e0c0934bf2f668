#pragma once
// The DEM reference case's collapse set-up, shared by `grainflow-bench dem` and the MPI bench
// (grainflow-bench-parallel-dem): the D1 column's settled packing (cached by `grainflow-bench dem`), its
// tank and its glass.
#include <cstdint>

#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/particles.hpp"

namespace grainflow::bench {

inline constexpr double kReferenceL0 = 0.0975, kReferenceH0 = 0.049, kReferenceWidth = 0.004,
                        kReferenceDiameter = 8e-4;

// The collapse set-up: tank 0.3 m long, periodic slab of the packing's width, gate removed.
inline dem::EngineConfig reference_collapse_config(double width, int threads) {
  dem::EngineConfig e;
  e.dt = 2e-6;
  e.skin = 2e-4;
  e.threads = threads;
  e.tank.length = 0.3;
  e.tank.width = width;
  e.tank.height = 0.1;
  e.tank.periodic_y = true;
  e.gate.mode = dem::GateMode::absent;
  return e;
}

inline dem::MaterialSet reference_materials(double rolling_friction) {
  const dem::Material glass{"glass", 2500.0, 5e7, 0.45};
  return dem::MaterialSet::single(glass, dem::Interaction{0.9, 0.4, rolling_friction}, glass,
                                  dem::Interaction{0.9, 0.4, rolling_friction});
}

// `copies` copies of the packing side by side in y (ids offset by the packing's size per copy): the ~1M
// case is 23 copies, a 92 mm wide slab.
inline dem::ParticleStore tile_y(const dem::ParticleStore& base, int copies) {
  dem::ParticleStore p;
  const auto n = static_cast<std::uint32_t>(base.size());
  for (int c = 0; c < copies; ++c)
    for (std::size_t i = 0; i < base.size(); ++i)
      p.add(base.id[i] + static_cast<std::uint32_t>(c) * n,
            {base.x[i], base.y[i] + c * kReferenceWidth, base.z[i]}, base.radius[i], 2500.0, base.type[i],
            base.color[i]);
  return p;
}

// The full-width tank at paper resolution from the slab's packing: 25 copies across 0.1 m between side walls,
// without the grains of the first and last copy that would cross a wall (they lay across the slab's periodic
// boundary). Not the walls' own packing (no wall layering), but the column, the grain count and the tank of
// a full-width run.
inline constexpr double kFullWidth = 0.1;
inline constexpr int kFullWidthCopies = 25;
inline dem::ParticleStore tile_between_walls(const dem::ParticleStore& base) {
  const dem::ParticleStore tiled = tile_y(base, kFullWidthCopies);
  dem::ParticleStore p;
  for (std::size_t i = 0; i < tiled.size(); ++i)
    if (tiled.y[i] - tiled.radius[i] >= 0.0 && tiled.y[i] + tiled.radius[i] <= kFullWidth)
      p.add(tiled.id[i], {tiled.x[i], tiled.y[i], tiled.z[i]}, tiled.radius[i], 2500.0, tiled.type[i],
            tiled.color[i]);
  return p;
}

}  // namespace grainflow::bench
