// Collapse measurements on grain arrangements with known answers.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "grainflow/solver/collapse/diagnostics.hpp"

namespace grainflow::collapse {
namespace {

constexpr double d = 0.001;
constexpr double r = 0.5 * d;
const double cubic_phi = std::numbers::pi / 6.0;  // simple cubic packing of equal spheres

struct Grains {
  std::vector<double> x, y, z, radius, vx, vy, vz, mass;
  void add(double px, double py, double pz, double v = 0.0) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(pz);
    radius.push_back(r);
    vx.push_back(v);
    vy.push_back(0.0);
    vz.push_back(0.0);
    mass.push_back(2500.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r);
  }
  GrainState state() const { return {x, y, z, radius, vx, vy, vz, mass}; }
};

ProfileSettings settings() {
  ProfileSettings s;
  s.tank_length = 0.2;
  s.slab_width = 5 * d;
  s.grain_diameter = d;
  s.phi0 = cubic_phi;
  return s;
}

// Simple cubic block [0, nx d] x [0, 5 d] x [0, nz d]: solid fraction pi/6, surface at nz d.
Grains block(int nx, int nz) {
  Grains g;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < nz; ++k) g.add((i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d);
  return g;
}

TEST(CollapseDiagnostics, RectangularBlockHasFlatTopFrontAndPackingFraction) {
  const Grains g = block(40, 20);
  const auto s = settings();
  const auto profile = surface_profile(g.state(), s);
  for (std::size_t i = 0; i < profile.x.size(); ++i) {
    if (profile.x[i] < 0.04) {
      // Slices of d/2 split each lattice layer exactly in half: the phi0/2 crossing is exactly the top.
      EXPECT_NEAR(profile.h[i], 0.020, 1e-9) << profile.x[i];
    } else if (profile.x[i] > 0.041) {
      EXPECT_EQ(profile.h[i], 0.0) << profile.x[i];
    }
  }
  const auto m = measure_collapse(g.state(), s, profile);
  EXPECT_NEAR(m.max_height, 0.020, 1e-9);
  // The front of a vertical face is resolved to one bin (2 d), documented in diagnostics.hpp.
  EXPECT_NEAR(m.front_x, 0.040, 2 * d);
  EXPECT_NEAR(m.furthest_grain_x, 0.040, 1e-12);
  EXPECT_NEAR(m.phi_mean / cubic_phi, 1.0, 1e-9);
  EXPECT_EQ(m.kinetic_energy, 0.0);
  EXPECT_EQ(m.moving_fraction, 0.0);
}

TEST(CollapseDiagnostics, IsolatedGrainsDoNotMoveTheSurfaceOrTheFront) {
  Grains g = block(40, 20);
  const auto s = settings();
  const auto before = measure_collapse(g.state(), s, surface_profile(g.state(), s));
  g.add(0.010, 0.0025, 0.035);   // a saltating grain above the column
  g.add(0.120, 0.0025, 0.0005);  // a grain that rolled far ahead
  const auto profile = surface_profile(g.state(), s);
  const auto after = measure_collapse(g.state(), s, profile);
  EXPECT_NEAR(after.max_height, before.max_height, 1e-12);
  EXPECT_NEAR(after.front_x, before.front_x, 1e-12);
  EXPECT_NEAR(after.furthest_grain_x, 0.1205, 1e-12);
}

TEST(CollapseDiagnostics, WedgeProfileFollowsTheSlope) {
  // Lattice wedge under z = H (1 - x / L): h(x) tracks the slope within the lattice's one-grain steps.
  Grains g;
  const double height = 0.030, length = 0.060;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 30; ++k) {
        const double px = (i + 0.5) * d, pz = (k + 0.5) * d;
        if (pz < height * (1.0 - px / length)) g.add(px, (j + 0.5) * d, pz);
      }
  const auto s = settings();
  const auto profile = surface_profile(g.state(), s);
  for (std::size_t i = 0; i < profile.x.size(); ++i) {
    const double x = profile.x[i];
    if (x < 0.004 || x > 0.054) continue;
    EXPECT_NEAR(profile.h[i], height * (1.0 - x / length), 1.5 * d) << x;
  }
  const auto m = measure_collapse(g.state(), s, profile);
  // The deposit is one grain thick where H (1 - x/L) = d: x = L (1 - d/H) = 58 mm.
  EXPECT_NEAR(m.front_x, length * (1.0 - d / height), 2 * d);
}

TEST(CollapseDiagnostics, KineticEnergyAndMovingFraction) {
  Grains g;
  g.add(0.01, 0.0025, 0.0005, 0.2);
  g.add(0.02, 0.0025, 0.0005, 0.0);
  const auto s = settings();
  const auto m = measure_collapse(g.state(), s, surface_profile(g.state(), s));
  EXPECT_NEAR(m.kinetic_energy, 0.5 * g.mass[0] * 0.04, 1e-18);
  EXPECT_NEAR(m.max_speed, 0.2, 1e-15);
  EXPECT_NEAR(m.moving_fraction, 0.5, 1e-15);
}

// The balances' terms: E_p = sum m g z and p = sum m v, against the sums written out (9.81 m/s^2, the
// solver's g). The sums are exact to the last bits of the largest term (collapse/exact_sum.hpp), so 1e-15
// relative.
TEST(CollapseDiagnostics, PotentialEnergyAndMomentumAreTheGrainsSums) {
  Grains g;
  g.add(0.01, 0.0025, 0.0005, 0.2);
  g.add(0.02, 0.0025, 0.0035, -0.5);
  g.add(0.03, 0.0025, 0.0105, 0.0);
  g.vz[1] = 0.3;
  g.vy[2] = -0.1;
  const auto s = settings();
  const auto m = measure_collapse(g.state(), s, surface_profile(g.state(), s));
  const double mass = g.mass[0];
  const double energy = mass * 9.81 * (0.0005 + 0.0035 + 0.0105);
  EXPECT_NEAR(m.potential_energy, energy, 1e-15 * energy);
  EXPECT_NEAR(m.momentum[0], mass * (0.2 - 0.5), 1e-15 * mass);
  EXPECT_NEAR(m.momentum[1], mass * -0.1, 1e-15 * mass);
  EXPECT_NEAR(m.momentum[2], mass * 0.3, 1e-15 * mass);
  // At rest the momentum is zero exactly, and the energy of grains on the floor is m g r each.
  Grains rest;
  rest.add(0.01, 0.0025, r);
  rest.add(0.02, 0.0025, r);
  const auto m0 = measure_collapse(rest.state(), s, surface_profile(rest.state(), s));
  EXPECT_EQ(m0.momentum[0], 0.0);
  EXPECT_EQ(m0.momentum[2], 0.0);
  EXPECT_NEAR(m0.potential_energy, 2.0 * mass * 9.81 * r, 1e-15 * mass * 9.81 * r);
}

}  // namespace
}  // namespace grainflow::collapse
