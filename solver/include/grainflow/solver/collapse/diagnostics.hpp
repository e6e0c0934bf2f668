#pragma once
// Measurements of a granular collapse (paper sections 4.1, 4.3, 4.4), computed from the grains alone:
// surface profile h(x), front position and runout, maximum height, mean solid volume fraction under the
// surface, kinetic energy and motion statistics.
#include <span>
#include <vector>

#include "grainflow/solver/collapse/grain_reduction.hpp"
#include "grainflow/solver/mapping/solid_fraction_field.hpp"

namespace grainflow::collapse {

struct GrainState {
  std::span<const double> x, y, z, radius;
  std::span<const double> vx, vy, vz;
  std::span<const double> mass;
  std::span<const double> wx = {}, wy = {}, wz = {};  // optional: adds rotational energy 1/5 m r^2 w^2
};

struct ProfileSettings {
  double tank_length = 0.3;   // bins tile [0, tank_length)
  double slab_width = 0.004;  // y extent the grains occupy (the periodic slab or the tank width)
  double grain_diameter = 0.0008;
  double phi0 = 0.61;  // reference packing: the surface is where the solid fraction falls to phi0 / 2
  double bin_width_in_d = 2.0;     // x bins of about two grain diameters (paper Figs 6, 11)
  double slice_height_in_d = 0.5;  // z slices of the column-averaged solid-fraction profile
};

struct SurfaceProfile {
  std::vector<double> x;  // bin centres, m
  std::vector<double> h;  // surface height per bin, m (0 where there are no grains)
  double bin_width = 0.0;
};

// h(x): in each x bin, the column-averaged solid fraction f(z) on slices of slice_height_in_d d (grain
// volumes split exactly by slabs, so f is smooth); h is the highest height where f falls through phi0/2,
// interpolated between slice centres. For a smooth drop this equals the equivalent-volume height
// integral(f dz) / phi0, and isolated grains above the surface (f ~ 0.05) do not count.
// `reduction`: how the parts of the grains combine (collapse/grain_reduction.hpp); the default, all grains
// given here. The sums are exact (collapse/exact_sum.hpp): the same bits for any split of the grains.
SurfaceProfile surface_profile(const GrainState& grains, const ProfileSettings& settings,
                               const GrainReduction& reduction = whole_grains());

// The width of the profile's x bins: tank_length over floor(tank_length / (bin_width_in_d d)) bins.
double profile_bin_width(const ProfileSettings& settings);

struct CollapseMeasures {
  double front_x = 0.0;               // furthest x where the deposit is at least one grain diameter thick, m
  double furthest_grain_x = 0.0;      // max(x + r), m
  double max_height = 0.0;            // max h(x), m
  double solid_volume = 0.0;          // sum of grain volumes, m^3
  double volume_under_surface = 0.0;  // integral of h(x) dx times the slab width, m^3
  double phi_mean = 0.0;              // solid_volume / volume_under_surface (paper Fig. 13 before / phi0)
  double kinetic_energy = 0.0;        // J
  double potential_energy = 0.0;      // sum m g z of the grains' centres above the floor (z = 0), J
  double momentum[3] = {0.0, 0.0, 0.0};  // sum m v along x, y, z, kg m/s
  double max_speed = 0.0;                // m/s
  double moving_fraction = 0.0;          // share of grains faster than moving_speed
};

// The energies and the momentum give the balances of a run: E_k + E_p falls by what the contacts and the
// fluid dissipate (less the work of the lifting gate), and the momentum changes by the impulse of gravity,
// the floor, the walls and the gate.
// Front: the last bin with h >= d, interpolated linearly towards the next bin centre to where h = d
// (resolution: one bin, ~2 d). A grain counts as moving above 0.01 sqrt(g d) (~1 mm/s for d = 0.8 mm).
// `profile`: surface_profile of the same grains (all parts' combined).
CollapseMeasures measure_collapse(const GrainState& grains, const ProfileSettings& settings,
                                  const SurfaceProfile& profile,
                                  const GrainReduction& reduction = whole_grains());

}  // namespace grainflow::collapse
