#include "grainflow/solver/parallel/owned_grains.hpp"

namespace grainflow::parallel {

void copy_owned_grains(const DistributedDem& dem, OwnedGrains& out) {
  const dem::Engine* engine = dem.local_engine();
  const std::vector<std::uint32_t> none;
  const std::vector<std::uint32_t>& slots = engine ? dem.owned_slots() : none;
  const dem::ParticleStore* p = engine ? &engine->particles() : nullptr;
  const bool spins = p && !p->wx.empty();
  auto copy = [&](const std::vector<double>* from, std::vector<double>& to) {
    to.resize(from ? slots.size() : 0);
    for (std::size_t k = 0; from && k < slots.size(); ++k) to[k] = (*from)[slots[k]];
  };
  copy(p ? &p->x : nullptr, out.x);
  copy(p ? &p->y : nullptr, out.y);
  copy(p ? &p->z : nullptr, out.z);
  copy(p ? &p->radius : nullptr, out.radius);
  copy(p ? &p->vx : nullptr, out.vx);
  copy(p ? &p->vy : nullptr, out.vy);
  copy(p ? &p->vz : nullptr, out.vz);
  copy(p ? &p->mass : nullptr, out.mass);
  copy(spins ? &p->wx : nullptr, out.wx);
  copy(spins ? &p->wy : nullptr, out.wy);
  copy(spins ? &p->wz : nullptr, out.wz);
}

}  // namespace grainflow::parallel
