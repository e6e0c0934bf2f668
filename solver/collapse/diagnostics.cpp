#include "grainflow/solver/collapse/diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::collapse {
namespace {

constexpr double gravity = physical_constants::gravity;

double sphere_volume(double r) {
  return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

long profile_bins(const ProfileSettings& s) {
  return std::max(1L, static_cast<long>(std::floor(s.tank_length / (s.bin_width_in_d * s.grain_diameter))));
}

}  // namespace

double profile_bin_width(const ProfileSettings& s) {
  return s.tank_length / static_cast<double>(profile_bins(s));
}

SurfaceProfile surface_profile(const GrainState& g, const ProfileSettings& s,
                               const GrainReduction& reduction) {
  SurfaceProfile profile;
  const double d = s.grain_diameter;
  const long bins = profile_bins(s);
  profile.bin_width = profile_bin_width(s);
  const double dz = s.slice_height_in_d * d;
  double maxima[2] = {0.0, 0.0};  // the top of the grains, the largest radius
  for (std::size_t p = 0; p < g.z.size(); ++p) {
    maxima[0] = std::max(maxima[0], g.z[p] + g.radius[p]);
    maxima[1] = std::max(maxima[1], g.radius[p]);
  }
  reduction.max(maxima);
  const long slices = static_cast<long>(std::ceil(maxima[0] / dz)) + 2;

  // Solid volume per (bin, slice), split exactly along x and z; each share at most the largest grain's
  // volume.
  const ExactScale scale(sphere_volume(maxima[1]));
  std::vector<ExactSum> volume(static_cast<std::size_t>(bins * slices));
  constexpr int capacity = 64;
  double fx[capacity], fz[capacity];
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    const double r = g.radius[p];
    const double v = sphere_volume(r);
    long i0 = 0, k0 = 0;
    const int nx = mapping::sphere_axis_split(g.x[p], r, 0.0, profile.bin_width, i0, fx, capacity);
    const int nz = mapping::sphere_axis_split(g.z[p], r, 0.0, dz, k0, fz, capacity);
    for (int a = 0; a < nx; ++a) {
      const long i = std::clamp(i0 + a, 0L, bins - 1);  // a wall overlap stays in the edge bin
      for (int c = 0; c < nz; ++c) {
        const long k = std::clamp(k0 + c, 0L, slices - 1);
        scale.add(volume[static_cast<std::size_t>(i * slices + k)], v * fx[a] * fz[c]);
      }
    }
  }
  reduction.sum(volume);

  const double cell_volume = profile.bin_width * dz * s.slab_width;
  const double threshold = 0.5 * s.phi0;
  profile.x.resize(static_cast<std::size_t>(bins));
  profile.h.assign(static_cast<std::size_t>(bins), 0.0);
  std::vector<double> column(static_cast<std::size_t>(slices));
  for (long i = 0; i < bins; ++i) {
    profile.x[static_cast<std::size_t>(i)] = (static_cast<double>(i) + 0.5) * profile.bin_width;
    for (long k = 0; k < slices; ++k)
      column[static_cast<std::size_t>(k)] = scale.value(volume[static_cast<std::size_t>(i * slices + k)]);
    for (long k = slices - 1; k >= 0; --k) {
      const double f = column[static_cast<std::size_t>(k)] / cell_volume;
      if (f < threshold) continue;
      // f(z) crosses the threshold between the centre of slice k and that of slice k + 1.
      const double f_above = k + 1 < slices ? column[static_cast<std::size_t>(k + 1)] / cell_volume : 0.0;
      const double centre = (static_cast<double>(k) + 0.5) * dz;
      profile.h[static_cast<std::size_t>(i)] = centre + dz * (f - threshold) / (f - f_above);
      break;
    }
  }
  return profile;
}

CollapseMeasures measure_collapse(const GrainState& g, const ProfileSettings& s,
                                  const SurfaceProfile& profile, const GrainReduction& reduction) {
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

  // A grain's kinetic energy, translation and (when the spins are given) rotation.
  auto energy = [&](std::size_t p) {
    const double r = g.radius[p];
    double e = 0.5 * g.mass[p] * (g.vx[p] * g.vx[p] + g.vy[p] * g.vy[p] + g.vz[p] * g.vz[p]);
    if (!g.wx.empty()) {
      const double w2 = g.wx[p] * g.wx[p] + g.wy[p] * g.wy[p] + g.wz[p] * g.wz[p];
      e += 0.5 * 0.4 * g.mass[p] * r * r * w2;  // I = 2/5 m r^2, solid sphere
    }
    return e;
  };
  // A grain's potential energy above the floor, m g z.
  auto height_energy = [&](std::size_t p) { return g.mass[p] * gravity * g.z[p]; };
  // The maxima, and the scales of the sums: the largest radius, grain energies and momentum component.
  // furthest x + r, fastest speed, largest r, largest kinetic energy, largest |m g z|, largest |m v_a|
  double maxima[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    const double v2 = g.vx[p] * g.vx[p] + g.vy[p] * g.vy[p] + g.vz[p] * g.vz[p];
    maxima[0] = std::max(maxima[0], g.x[p] + g.radius[p]);
    maxima[1] = std::max(maxima[1], std::sqrt(v2));
    maxima[2] = std::max(maxima[2], g.radius[p]);
    maxima[3] = std::max(maxima[3], energy(p));
    maxima[4] = std::max(maxima[4], std::fabs(height_energy(p)));
    const double largest_v = std::max({std::fabs(g.vx[p]), std::fabs(g.vy[p]), std::fabs(g.vz[p])});
    maxima[5] = std::max(maxima[5], g.mass[p] * largest_v);
  }
  reduction.max(maxima);
  m.furthest_grain_x = maxima[0];
  m.max_speed = maxima[1];

  const double moving_speed = 0.01 * std::sqrt(gravity * d);
  const ExactScale volume_scale(sphere_volume(maxima[2])), energy_scale(maxima[3]), count_scale(1.0),
      height_scale(maxima[4]), momentum_scale(maxima[5]);
  // solid volume, kinetic energy, moving grains, grains, potential energy, momentum x, y, z
  ExactSum sums[8];
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    volume_scale.add(sums[0], sphere_volume(g.radius[p]));
    energy_scale.add(sums[1], energy(p));
    const double v2 = g.vx[p] * g.vx[p] + g.vy[p] * g.vy[p] + g.vz[p] * g.vz[p];
    if (std::sqrt(v2) > moving_speed) count_scale.add(sums[2], 1.0);
    count_scale.add(sums[3], 1.0);
    height_scale.add(sums[4], height_energy(p));
    momentum_scale.add(sums[5], g.mass[p] * g.vx[p]);
    momentum_scale.add(sums[6], g.mass[p] * g.vy[p]);
    momentum_scale.add(sums[7], g.mass[p] * g.vz[p]);
  }
  reduction.sum(sums);
  m.solid_volume = volume_scale.value(sums[0]);
  m.kinetic_energy = energy_scale.value(sums[1]);
  m.potential_energy = height_scale.value(sums[4]);
  for (int a = 0; a < 3; ++a) m.momentum[a] = momentum_scale.value(sums[5 + a]);
  const double moving = count_scale.value(sums[2]), grains = count_scale.value(sums[3]);
  if (grains > 0.0) m.moving_fraction = moving / grains;
  if (m.volume_under_surface > 0.0) m.phi_mean = m.solid_volume / m.volume_under_surface;
  return m;
}

}  // namespace grainflow::collapse
