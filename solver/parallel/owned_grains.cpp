#include "grainflow/solver/parallel/owned_grains.hpp"

namespace grainflow::parallel {

void copy_owned_grains(const DistributedDem& dem, OwnedGrains& out) {
  std::vector<double>* const to[] = {&out.x,  &out.y,    &out.z,  &out.radius, &out.vx, &out.vy,
                                     &out.vz, &out.mass, &out.wx, &out.wy,     &out.wz};
  const dem::Engine* engine = dem.local_engine();
  if (!engine) {
    for (std::vector<double>* v : to) v->clear();
    return;
  }
  const dem::ParticleStore& p = engine->particles();
  const std::vector<double>* const from[] = {&p.x,  &p.y,    &p.z,  &p.radius, &p.vx, &p.vy,
                                             &p.vz, &p.mass, &p.wx, &p.wy,     &p.wz};
  const std::vector<std::uint32_t>& slots = dem.owned_slots();
  for (std::size_t a = 0; a < std::size(to); ++a) {
    std::vector<double>& v = *to[a];
    const std::vector<double>& src = *from[a];
    v.resize(src.empty() ? 0 : slots.size());  // the spins stay empty when the engine keeps none
    for (std::size_t k = 0; k < v.size(); ++k) v[k] = src[slots[k]];
  }
}

}  // namespace grainflow::parallel
