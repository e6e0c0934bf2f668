#pragma once
// A deterministic random deposit for the tests of the grain measures split into parts
// (test_grain_series.cpp here, test_rank_grain_reduction.cpp on MPI ranks): a collapsing column's shape, a
// wedge falling from h0 at x = 0 to the floor at 3 l0, with radii, velocities and spins of every size.
#include <cmath>
#include <cstddef>
#include <numbers>
#include <random>
#include <vector>

#include "grainflow/solver/collapse/diagnostics.hpp"

namespace grainflow::test {

struct RandomGrains {
  std::vector<double> x, y, z, radius, vx, vy, vz, mass, wx, wy, wz;
  std::size_t size() const { return x.size(); }
  collapse::GrainState state() const { return {x, y, z, radius, vx, vy, vz, mass, wx, wy, wz}; }
  // The grains whose index `keep` accepts, in their order.
  template <class Keep>
  RandomGrains part(Keep keep) const {
    RandomGrains p;
    std::vector<double> RandomGrains::*arrays[] = {
        &RandomGrains::x,  &RandomGrains::y,  &RandomGrains::z,  &RandomGrains::radius,
        &RandomGrains::vx, &RandomGrains::vy, &RandomGrains::vz, &RandomGrains::mass,
        &RandomGrains::wx, &RandomGrains::wy, &RandomGrains::wz};
    for (std::size_t i = 0; i < size(); ++i)
      if (keep(i))
        for (auto a : arrays) (p.*a).push_back((this->*a)[i]);
    return p;
  }
};

// `n` grains of diameter d (±20 %) in a tank of width `width`; speeds up to 1 m/s, some at rest.
inline RandomGrains random_grains(std::size_t n, double d, double width, unsigned seed) {
  RandomGrains g;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double l0 = 0.02, h0 = 0.02;
  while (g.size() < n) {
    const double x = 3.0 * l0 * u(rng), z = h0 * u(rng);
    if (z > h0 * (1.0 - x / (3.0 * l0))) continue;  // outside the wedge
    const double r = 0.5 * d * (0.8 + 0.4 * u(rng));
    g.x.push_back(x);
    g.y.push_back(width * u(rng));
    g.z.push_back(z + r);
    g.radius.push_back(r);
    const bool at_rest = u(rng) < 0.3;
    for (auto* v : {&g.vx, &g.vy, &g.vz}) v->push_back(at_rest ? 0.0 : 2.0 * u(rng) - 1.0);
    for (auto* w : {&g.wx, &g.wy, &g.wz}) w->push_back(at_rest ? 0.0 : 200.0 * (2.0 * u(rng) - 1.0));
    g.mass.push_back(2500.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r);
  }
  return g;
}

inline collapse::ProfileSettings random_grains_settings(double d, double width) {
  collapse::ProfileSettings s;
  s.tank_length = 0.1;
  s.slab_width = width;
  s.grain_diameter = d;
  s.phi0 = 0.6;
  return s;
}

}  // namespace grainflow::test
