#pragma once
// Structure-of-arrays particle store: one contiguous array per component, indexed by local slot.
// Slots are permuted by spatial reordering; `id` is the particle's permanent identity.
#include <cstdint>
#include <vector>

#include "grainflow/solver/dem/vec3.hpp"

namespace grainflow::dem {

struct ParticleStore {
  std::vector<double> x, y, z;       // position (m)
  std::vector<double> vx, vy, vz;    // velocity (m/s)
  std::vector<double> wx, wy, wz;    // angular velocity (rad/s)
  std::vector<double> fx, fy, fz;    // total force of the last evaluation (N)
  std::vector<double> tx, ty, tz;    // total torque of the last evaluation (N m)
  std::vector<double> ex, ey, ez;    // external force added every step, e.g. fluid (N); zero by default
  std::vector<double> radius, mass;  // m, kg
  std::vector<double> inv_mass, inv_inertia;  // 1/m, 1/I with I = 2/5 m r^2 (solid sphere)
  std::vector<std::uint32_t> id;              // permanent identity
  std::vector<std::uint16_t> type;            // material index into MaterialSet::grains
  std::vector<std::int32_t> color;            // strip colour (assigned from initial x by packing)

  // A held per-grain force, a linear relaxation of the grain's velocity towards a reference velocity:
  // F_held = beta (u_ref - v), evaluated every DEM step with the grain's current velocity v while
  // beta [N s/m] and u_ref [m/s] stay fixed (whoever sets them holds them over a number of steps).
  // held_impulse accumulates F_held dt [N s] (the owner reads and resets it). The CFD-DEM coupling
  // (solver/coupling/cfd_dem_coupling.cpp) sets the drag this way: beta from its drag law, u_ref the fluid
  // velocity at the grain. Empty unless enable_held_force() was called; permuted with the other arrays.
  std::vector<double> held_beta, held_ux, held_uy, held_uz;
  std::vector<double> held_impulse_x, held_impulse_y, held_impulse_z;
  bool held_force_enabled() const { return held_force_enabled_; }
  void enable_held_force();

  std::size_t size() const { return x.size(); }
  // Appends a solid sphere at rest; returns its slot.
  std::size_t add(std::uint32_t pid, Vec3 pos, double r, double density, std::uint16_t material = 0,
                  std::int32_t strip = 0);
  Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Vec3 angular_velocity(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
  void set_velocity(std::size_t i, Vec3 v);
  void set_angular_velocity(std::size_t i, Vec3 w);
  // new slot k takes old slot order[k].
  void permute(const std::vector<std::uint32_t>& order);
  // Keeps the grains at `kept` (ascending slots) in slots 0 .. kept.size() - 1, in that order, grows (or
  // shrinks) the store to `size` slots, and writes grain g of `from` into slot at[g] (held values: from's, or
  // zero where `from` keeps none). Every slot from kept.size() on must be written (a rank's grains after a
  // migration, Engine::exchange_grains).
  void keep_and_place(const std::vector<std::uint32_t>& kept, std::size_t size, const ParticleStore& from,
                      const std::vector<std::uint32_t>& at);
  // Slot of a given id (linear search; for tests and diagnostics, not the hot path).
  std::size_t slot_of(std::uint32_t pid) const;

 private:
  std::vector<std::vector<double>*> held_force_arrays();
  bool held_force_enabled_ = false;
};

}  // namespace grainflow::dem
