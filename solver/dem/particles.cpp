#include "grainflow/solver/dem/particles.hpp"

#include <numbers>
#include <stdexcept>

namespace grainflow::dem {

std::size_t ParticleStore::add(std::uint32_t pid, Vec3 pos, double r, double density, std::uint16_t material,
                               std::int32_t strip) {
  if (!(r > 0.0)) throw std::invalid_argument("ParticleStore::add: radius must be > 0");
  const double m = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  for (auto* v : {&vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &ex, &ey, &ez})
    v->push_back(0.0);
  x.push_back(pos.x);
  y.push_back(pos.y);
  z.push_back(pos.z);
  radius.push_back(r);
  mass.push_back(m);
  inv_mass.push_back(1.0 / m);
  inv_inertia.push_back(1.0 / (0.4 * m * r * r));  // I = 2/5 m r^2
  id.push_back(pid);
  type.push_back(material);
  color.push_back(strip);
  if (held_force_enabled_)
    for (auto* v : held_force_arrays()) v->push_back(0.0);
  return x.size() - 1;
}

std::vector<std::vector<double>*> ParticleStore::held_force_arrays() {
  return {&held_beta, &held_ux, &held_uy, &held_uz, &held_impulse_x, &held_impulse_y, &held_impulse_z};
}

void ParticleStore::enable_held_force() {
  held_force_enabled_ = true;
  for (auto* v : held_force_arrays()) v->assign(size(), 0.0);
}

void ParticleStore::set_velocity(std::size_t i, Vec3 v) {
  vx[i] = v.x;
  vy[i] = v.y;
  vz[i] = v.z;
}

void ParticleStore::set_angular_velocity(std::size_t i, Vec3 w) {
  wx[i] = w.x;
  wy[i] = w.y;
  wz[i] = w.z;
}

namespace {
template <class T>
void apply(std::vector<T>& v, const std::vector<std::uint32_t>& order, std::vector<T>& tmp) {
  tmp.resize(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) tmp[k] = v[order[k]];
  v.swap(tmp);
}
}  // namespace

void ParticleStore::permute(const std::vector<std::uint32_t>& order) {
  if (order.size() != size()) throw std::invalid_argument("ParticleStore::permute: wrong size");
  std::vector<double> tmp;
  for (auto* v : {&x,  &y,  &z,  &vx, &vy, &vz, &wx, &wy,     &wz,   &fx,       &fy,
                  &fz, &tx, &ty, &tz, &ex, &ey, &ez, &radius, &mass, &inv_mass, &inv_inertia})
    apply(*v, order, tmp);
  if (held_force_enabled_)
    for (auto* v : held_force_arrays()) apply(*v, order, tmp);
  std::vector<std::uint32_t> t32;
  apply(id, order, t32);
  std::vector<std::uint16_t> t16;
  apply(type, order, t16);
  std::vector<std::int32_t> ti;
  apply(color, order, ti);
}

namespace {
template <class T>
void keep_place(std::vector<T>& v, const std::vector<std::uint32_t>& kept, std::size_t size,
                const std::vector<T>* from, const std::vector<std::uint32_t>& at) {
  for (std::size_t k = 0; k < kept.size(); ++k) v[k] = v[kept[k]];  // kept[k] >= k: in place
  v.resize(size);
  for (std::size_t g = 0; g < at.size(); ++g) v[at[g]] = from ? (*from)[g] : T{};
}
}  // namespace

void ParticleStore::keep_and_place(const std::vector<std::uint32_t>& kept, std::size_t size,
                                   const ParticleStore& from, const std::vector<std::uint32_t>& at) {
  if (at.size() != from.size()) throw std::invalid_argument("ParticleStore::keep_and_place: wrong size");
  using Member = std::vector<double> ParticleStore::*;
  static constexpr Member kDoubles[] = {
      &ParticleStore::x,        &ParticleStore::y,          &ParticleStore::z,      &ParticleStore::vx,
      &ParticleStore::vy,       &ParticleStore::vz,         &ParticleStore::wx,     &ParticleStore::wy,
      &ParticleStore::wz,       &ParticleStore::fx,         &ParticleStore::fy,     &ParticleStore::fz,
      &ParticleStore::tx,       &ParticleStore::ty,         &ParticleStore::tz,     &ParticleStore::ex,
      &ParticleStore::ey,       &ParticleStore::ez,         &ParticleStore::radius, &ParticleStore::mass,
      &ParticleStore::inv_mass, &ParticleStore::inv_inertia};
  static constexpr Member kHeld[] = {&ParticleStore::held_beta,      &ParticleStore::held_ux,
                                     &ParticleStore::held_uy,        &ParticleStore::held_uz,
                                     &ParticleStore::held_impulse_x, &ParticleStore::held_impulse_y,
                                     &ParticleStore::held_impulse_z};
  for (const Member m : kDoubles) keep_place(this->*m, kept, size, &(from.*m), at);
  if (held_force_enabled_)
    for (const Member m : kHeld)
      keep_place(this->*m, kept, size, from.held_force_enabled() ? &(from.*m) : nullptr, at);
  keep_place(id, kept, size, &from.id, at);
  keep_place(type, kept, size, &from.type, at);
  keep_place(color, kept, size, &from.color, at);
}

std::size_t ParticleStore::slot_of(std::uint32_t pid) const {
  for (std::size_t i = 0; i < id.size(); ++i)
    if (id[i] == pid) return i;
  throw std::out_of_range("ParticleStore::slot_of: no particle with id " + std::to_string(pid));
}

}  // namespace grainflow::dem
