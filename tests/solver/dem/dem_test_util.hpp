#pragma once
// Shared set-up for the DEM tests: glass grains of the paper (the DEM reference case) and small tanks.
#include <cmath>
#include <cstdio>
#include <string>

#include "grainflow/solver/dem/engine.hpp"

namespace grainflow::dem::test {

inline Material glass() {
  return Material{"glass", 2500.0, 5e7, 0.45};
}

inline MaterialSet glass_set(double e = 0.9, double mu = 0.4, double mu_wall = 0.4, double mu_r = 0.0) {
  return MaterialSet::single(glass(), Interaction{e, mu, mu_r}, glass(), Interaction{e, mu_wall, mu_r});
}

// A closed box with no gravity, far from every wall unless the test says otherwise.
inline EngineConfig free_space(double dt, double size = 0.05) {
  EngineConfig c;
  c.dt = dt;
  c.gravity = {0.0, 0.0, 0.0};
  c.skin = 1e-4;
  c.threads = 1;
  c.tank.length = size;
  c.tank.width = size;
  c.tank.height = size;
  c.tank.periodic_y = false;
  return c;
}

// Prints one "analytic vs simulated" line with the relative error, the tolerance and its source.
inline double report(const std::string& what, double analytic, double simulated, double tol,
                     const std::string& source) {
  const double err = std::fabs(simulated - analytic) / std::fabs(analytic);
  std::printf("%-46s analytic %.6e  simulated %.6e  rel.err %.2e  (tol %.0e: %s)\n", what.c_str(), analytic,
              simulated, err, tol, source.c_str());
  return err;
}

}  // namespace grainflow::dem::test
