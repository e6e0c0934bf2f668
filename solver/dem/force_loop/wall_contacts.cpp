#include "wall_contacts.hpp"

#include <algorithm>

#include "grainflow/solver/dem/hertz_mindlin.hpp"
#include "grainflow/solver/dem/loop_hints.hpp"

namespace grainflow::dem::force_loop {

void mark_wall_candidates(const WallPass& w, const GrainArrays& g, std::size_t i0, std::size_t i1) {
  const double* const px = g.x;
  const double* const py = g.y;
  const double* const pz = g.z;
  const double* const rad = g.radius;
  const std::uint8_t* const held = w.held;
  std::uint8_t* const near = w.near;
  const double gate_x0 = w.gate_x0, gate_x1 = w.gate_x1;
  const bool gate_on = w.gate_on;
  GRAINFLOW_IVDEP
  for (std::size_t i = i0; i < i1; ++i) {
    const bool gate_near = (px[i] + rad[i] > gate_x0) & (px[i] - rad[i] < gate_x1);
    near[i] = static_cast<std::uint8_t>(held[i] | ((gate_on & gate_near) ? 1U : 0U));
  }
  for (std::size_t s = 0; s < w.nplanes; ++s) {
    const Vec3 point = w.planes[s].point, normal = w.planes[s].normal;
    GRAINFLOW_IVDEP
    for (std::size_t i = i0; i < i1; ++i) {
      const double dist = dot(Vec3{px[i], py[i], pz[i]} - point, normal);
      near[i] = static_cast<std::uint8_t>(near[i] | (dist < rad[i] ? 1U : 0U));
    }
  }
}

namespace {

// The planes and the gate on grain i (marked near): the wall law per touching slot, a slot's history
// cleared where its contact ended; `held` (the grain's bits of WallPass::held) updated.
template <class Normal, bool kRolling>
[[gnu::always_inline]] inline void add_wall_contacts(const WallPass& w, const ForceLoopArrays& a,
                                                     std::size_t i, unsigned& held, Vec3& f, Vec3& tq,
                                                     double& max_ratio) {
  const GrainArrays& g = a.grains;
  const Vec3 xi{g.x[i], g.y[i], g.z[i]};
  const double ri = g.radius[i];
  const double mi = g.mass[i];
  const Vec3 vi{g.vx[i], g.vy[i], g.vz[i]};
  const Vec3 wi{g.wx[i], g.wy[i], g.wz[i]};
  // The pair law with R* = r_i, m* = m_i. LIGGGHTS surface model for walls: wr = cr w_i / r_c (r_c =
  // centre-to-wall distance), vtr = vt + en x (cr w_i).
  const PairConstants& wpc = w.table->wall(a.type[i]);
  ShearHistory* wh = &w.shear[i * w.slots];
  RollHistory* whr = w.roll == nullptr ? nullptr : &w.roll[i * w.slots];  // non-null when kRolling
  // Clear a slot's history where it may be non-zero (held: elsewhere it is zero already).
  auto clear_wall = [&](std::size_t s) {
    const unsigned bit = 1U << s;
    if (held & bit) {
      wh[s].clear();
      if (whr) whr[s].clear();
      held &= ~bit;
    }
  };
  auto wall_contact = [&](Vec3 en, double dist, Vec3 vwall, std::size_t s) {
    ContactGeometry geo;
    geo.en = en;
    geo.deltan = ri - dist;
    geo.reff = ri;
    geo.meff = mi;
    geo.cri = ri - 0.5 * geo.deltan;
    geo.vr = vi - vwall;
    geo.w_lever = geo.cri * wi;
    geo.w_roll = (dist > 0.0 ? geo.cri / dist : 1.0) * wi;
    const ContactForce cf = contact_force<Normal, kRolling>(wpc, geo, w.dt, w.limit_force, w.shear_update,
                                                            wh[s], kRolling ? &whr[s] : nullptr);
    f += cf.force;
    tq += cf.torque;
    max_ratio = std::max(max_ratio, 0.5 * geo.deltan / ri);
    held |= 1U << s;
  };
  for (std::size_t s = 0; s < w.nplanes; ++s) {
    const double dist = dot(xi - w.planes[s].point, w.planes[s].normal);
    if (dist < ri)
      wall_contact(w.planes[s].normal, dist, Vec3{}, s);
    else
      clear_wall(s);
  }
  bool touching_gate = false;
  if (w.gate_on && xi.x + ri > w.gate_x0 && xi.x - ri < w.gate_x1) {
    if (const auto c = w.gate->contact(xi, ri, w.time)) {
      wall_contact(c->normal, c->distance, w.gate_velocity, w.nplanes);
      touching_gate = true;
    }
  }
  if (!touching_gate) clear_wall(w.nplanes);
}

// The held force at this step's (half-step) velocity v_i: F = beta (u_ref - v_i) with beta and u_ref held
// (ParticleStore::held_beta ...; the coupling's drag, whatever its law); its impulse F dt is accumulated for
// the owner (the coupling gives it to the fluid).
[[gnu::always_inline]] inline Vec3 held_relaxation_force(ParticleStore& p, std::size_t i, Vec3 vi,
                                                         double dt) {
  const double beta = p.held_beta[i];
  const Vec3 fd{beta * (p.held_ux[i] - vi.x), beta * (p.held_uy[i] - vi.y), beta * (p.held_uz[i] - vi.z)};
  p.held_impulse_x[i] += fd.x * dt;
  p.held_impulse_y[i] += fd.y * dt;
  p.held_impulse_z[i] += fd.z * dt;
  return fd;
}

}  // namespace

// A grain that is not marked touches no plane and not the gate (the marks use the same distances) and holds
// no wall history, so only the held force is left for it.
template <class Normal, bool kRolling>
void add_wall_and_held_forces(const WallPass& w, const ForceLoopArrays& a, std::size_t i0, std::size_t i1,
                              double& max_ratio) {
  const GrainSums& out = a.sums;
  ParticleStore* const held_force = w.held_force;
  // Local copies: the byte stores below may alias anything, so members of `w` would be reloaded per grain.
  const std::uint8_t* const near = w.near;
  std::uint8_t* const held_bits = w.held;
  for (std::size_t i = i0; i < i1; ++i) {
    const bool walls_near = near[i] != 0U;
    if (!walls_near && held_force == nullptr) continue;
    Vec3 f{out.fx[i], out.fy[i], out.fz[i]};
    Vec3 tq{out.tx[i], out.ty[i], out.tz[i]};
    if (walls_near) {
      unsigned held = held_bits[i];
      add_wall_contacts<Normal, kRolling>(w, a, i, held, f, tq, max_ratio);
      held_bits[i] = static_cast<std::uint8_t>(held);
    }
    if (held_force != nullptr)
      f += held_relaxation_force(*held_force, i, Vec3{a.grains.vx[i], a.grains.vy[i], a.grains.vz[i]}, w.dt);
    out.fx[i] = f.x;
    out.fy[i] = f.y;
    out.fz[i] = f.z;
    out.tx[i] = tq.x;
    out.ty[i] = tq.y;
    out.tz[i] = tq.z;
  }
}

#define GRAINFLOW_INSTANTIATE_WALLS(e, part)                                                                \
  template void add_wall_and_held_forces<part, true>(const WallPass&, const ForceLoopArrays&, std::size_t,  \
                                                     std::size_t, double&);                                 \
  template void add_wall_and_held_forces<part, false>(const WallPass&, const ForceLoopArrays&, std::size_t, \
                                                      std::size_t, double&);
GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_INSTANTIATE_WALLS)
#undef GRAINFLOW_INSTANTIATE_WALLS

}  // namespace grainflow::dem::force_loop
