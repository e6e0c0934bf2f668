#include "kick_drift.hpp"

#include <algorithm>

#include "force_arrays.hpp"
#include "grainflow/solver/dem/integrator.hpp"

namespace grainflow::dem::force_loop {

// The loop on raw pointers and selects (no branch): GCC vectorizes it. Through the store's vectors and with
// if/else, or a bool read inside the loop, it stayed scalar, reloading each array's pointer per grain.
template <bool kClosingKick, bool kPeriodic, bool kBodyForces>
void KickDrift::range(std::size_t i0, std::size_t i1, double& max_d2_out, unsigned& lost_out) const {
  const double half = 0.5 * dt;
  const double step = dt;
  const double w = tank.width, height = tank.height, length = tank.length;
  const Vec3 g = gravity;
  double* const __restrict x = p->x.data();
  double* const __restrict y = p->y.data();
  double* const __restrict z = p->z.data();
  double* const __restrict vx = p->vx.data();
  double* const __restrict vy = p->vy.data();
  double* const __restrict vz = p->vz.data();
  double* const __restrict wx = p->wx.data();
  double* const __restrict wy = p->wy.data();
  double* const __restrict wz = p->wz.data();
  double* const __restrict fx = p->fx.data();
  double* const __restrict fy = p->fy.data();
  double* const __restrict fz = p->fz.data();
  double* const __restrict tx = p->tx.data();
  double* const __restrict ty = p->ty.data();
  double* const __restrict tz = p->tz.data();
  const double* const __restrict ex = p->ex.data();
  const double* const __restrict ey = p->ey.data();
  const double* const __restrict ez = p->ez.data();
  const double* const __restrict mass = p->mass.data();
  const double* const __restrict im = p->inv_mass.data();
  const double* const __restrict ii = p->inv_inertia.data();
  const double* const __restrict bx = x0;
  const double* const __restrict by = y0;
  const double* const __restrict bz = z0;
  double max_d2 = 0.0;
  unsigned lost = 0;
#pragma omp simd reduction(max : max_d2) reduction(| : lost)
  for (std::size_t i = i0; i < i1; ++i) {
    const double a = half * im[i];
    const double b = half * ii[i];
    double ux = vx[i], uy = vy[i], uz = vz[i];
    double ox = wx[i], oy = wy[i], oz = wz[i];
    auto half_kick = [&] {
      ux = kicked(ux, a, fx[i]);
      uy = kicked(uy, a, fy[i]);
      uz = kicked(uz, a, fz[i]);
      ox = kicked(ox, b, tx[i]);
      oy = kicked(oy, b, ty[i]);
      oz = kicked(oz, b, tz[i]);
    };
    if constexpr (kClosingKick) half_kick();  // the previous step's
    half_kick();
    vx[i] = ux;
    vy[i] = uy;
    vz[i] = uz;
    wx[i] = ox;
    wy[i] = oy;
    wz[i] = oz;
    const double xn = drifted(x[i], step, ux);
    double yn = drifted(y[i], step, uy);
    const double zn = drifted(z[i], step, uz);
    if constexpr (kPeriodic) yn = yn < 0.0 ? yn + w : (yn >= w ? yn - w : yn);
    x[i] = xn;
    y[i] = yn;
    z[i] = zn;
    const double dx = xn - bx[i];
    const double dy = kPeriodic ? minimum_image(yn - by[i], w) : yn - by[i];
    const double dz = zn - bz[i];
    max_d2 = std::max(max_d2, dx * dx + dy * dy + dz * dz);
    // Negated tests so that NaN counts as lost.
    const bool inside =
        (zn >= 0.0) & (zn <= height) & (xn >= 0.0) & (xn <= length) & (kPeriodic | ((yn >= 0.0) & (yn <= w)));
    lost |= inside ? 0U : 1U;
    if constexpr (kBodyForces) {
      fx[i] = body_force(mass[i], g.x, ex[i]);
      fy[i] = body_force(mass[i], g.y, ey[i]);
      fz[i] = body_force(mass[i], g.z, ez[i]);
      tx[i] = 0.0;
      ty[i] = 0.0;
      tz[i] = 0.0;
    }
  }
  max_d2_out = std::max(max_d2_out, max_d2);
  lost_out |= lost;
}

template void KickDrift::range<false, false, false>(std::size_t, std::size_t, double&, unsigned&) const;
template void KickDrift::range<false, true, false>(std::size_t, std::size_t, double&, unsigned&) const;
template void KickDrift::range<true, false, true>(std::size_t, std::size_t, double&, unsigned&) const;
template void KickDrift::range<true, true, true>(std::size_t, std::size_t, double&, unsigned&) const;

}  // namespace grainflow::dem::force_loop
