#include "grainflow/solver/collapse/diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::collapse {
namespace {

constexpr double gravity = physical_constants::gravity;

}  // namespace

namespace {

long profile_bins(const ProfileSettings& s) {
  return std::max(1L, static_cast<long>(std::floor(s.tank_length / (s.bin_width_in_d * s.grain_diameter))));
}

}  // namespace

double profile_bin_width(const ProfileSettings& s) {
  return s.tank_length / static_cast<double>(profile_bins(s));
}

SurfaceProfile surface_profile(const GrainState& g, const ProfileSettings& s) {
  SurfaceProfile profile;
  const double d = s.grain_diameter;
  const long bins = profile_bins(s);
  profile.bin_width = profile_bin_width(s);
  const double dz = s.slice_height_in_d * d;
  double top = 0.0;
  for (std::size_t p = 0; p < g.z.size(); ++p) top = std::max(top, g.z[p] + g.radius[p]);
  const long slices = static_cast<long>(std::ceil(top / dz)) + 2;

  // Solid volume per (bin, slice), split exactly along x and z.
  std::vector<double> volume(static_cast<std::size_t>(bins * slices), 0.0);
  constexpr int capacity = 64;
  double fx[capacity], fz[capacity];
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    const double r = g.radius[p];
    const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    long i0 = 0, k0 = 0;
    const int nx = mapping::sphere_axis_split(g.x[p], r, 0.0, profile.bin_width, i0, fx, capacity);
    const int nz = mapping::sphere_axis_split(g.z[p], r, 0.0, dz, k0, fz, capacity);
    for (int a = 0; a < nx; ++a) {
      const long i = std::clamp(i0 + a, 0L, bins - 1);  // a wall overlap stays in the edge bin
      for (int c = 0; c < nz; ++c) {
        const long k = std::clamp(k0 + c, 0L, slices - 1);
        volume[static_cast<std::size_t>(i * slices + k)] += v * fx[a] * fz[c];
      }
    }
  }

  const double cell_volume = profile.bin_width * dz * s.slab_width;
  const double threshold = 0.5 * s.phi0;
  profile.x.resize(static_cast<std::size_t>(bins));
  profile.h.assign(static_cast<std::size_t>(bins), 0.0);
  for (long i = 0; i < bins; ++i) {
    profile.x[static_cast<std::size_t>(i)] = (static_cast<double>(i) + 0.5) * profile.bin_width;
    const double* column = &volume[static_cast<std::size_t>(i * slices)];
    for (long k = slices - 1; k >= 0; --k) {
      const double f = column[k] / cell_volume;
      if (f < threshold) continue;
      // f(z) crosses the threshold between the centre of slice k and that of slice k + 1.
      const double f_above = k + 1 < slices ? column[k + 1] / cell_volume : 0.0;
      const double centre = (static_cast<double>(k) + 0.5) * dz;
      profile.h[static_cast<std::size_t>(i)] = centre + dz * (f - threshold) / (f - f_above);
      break;
    }
  }
  return profile;
}

CollapseMeasures measure_collapse(const GrainState& g, const ProfileSettings& s,
                                  const SurfaceProfile& profile) {
  CollapseMeasures m;
  const double d = s.grain_diameter;
  const std::size_t bins = profile.h.size();

  // Front: the last bin at least one diameter thick, then where h(x) falls to d towards the next bin.
  for (std::size_t i = bins; i-- > 0;) {
    if (profile.h[i] < d) continue;
    const double h_next = i + 1 < bins ? profile.h[i + 1] : 0.0;
    m.front_x = profile.x[i] + profile.bin_width * (profile.h[i] - d) / (profile.h[i] - h_next);
    break;
  }
  for (std::size_t i = 0; i < bins; ++i) {
    m.max_height = std::max(m.max_height, profile.h[i]);
    m.volume_under_surface += profile.h[i] * profile.bin_width * s.slab_width;
  }

  const double moving_speed = 0.01 * std::sqrt(gravity * d);
  std::size_t moving = 0;
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    const double r = g.radius[p];
    m.solid_volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    m.furthest_grain_x = std::max(m.furthest_grain_x, g.x[p] + r);
    const double v2 = g.vx[p] * g.vx[p] + g.vy[p] * g.vy[p] + g.vz[p] * g.vz[p];
    double energy = 0.5 * g.mass[p] * v2;
    if (!g.wx.empty()) {
      const double w2 = g.wx[p] * g.wx[p] + g.wy[p] * g.wy[p] + g.wz[p] * g.wz[p];
      energy += 0.5 * 0.4 * g.mass[p] * r * r * w2;  // I = 2/5 m r^2, solid sphere
    }
    m.kinetic_energy += energy;
    const double speed = std::sqrt(v2);
    m.max_speed = std::max(m.max_speed, speed);
    if (speed > moving_speed) ++moving;
  }
  if (!g.x.empty()) m.moving_fraction = static_cast<double>(moving) / static_cast<double>(g.x.size());
  if (m.volume_under_surface > 0.0) m.phi_mean = m.solid_volume / m.volume_under_surface;
  return m;
}

}  // namespace grainflow::collapse
