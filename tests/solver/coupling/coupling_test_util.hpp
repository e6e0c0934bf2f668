#pragma once
// Shared set-up of the CFD-DEM coupling tests: glass grains, boxes of fluid, the single-sphere ODE.
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"
#include "grainflow/solver/coupling/drag_models.hpp"

namespace grainflow::coupling::test {

inline dem::MaterialSet glass_set(double e = 0.9, double mu = 0.4) {
  const dem::Material glass{"glass", 2500.0, 5e7, 0.45};
  return dem::MaterialSet::single(glass, dem::Interaction{e, mu, 0.0}, glass, dem::Interaction{e, mu, 0.0});
}

// A DEM box [0, lx] x [0, ly] x [0, lz] with walls (or a periodic slab in y) and gravity -g e_z.
inline dem::EngineConfig box_engine(double lx, double ly, double lz, bool periodic_y, double dt,
                                    double g = 9.81) {
  dem::EngineConfig c;
  c.dt = dt;
  c.gravity = {0.0, 0.0, -g};
  c.skin = 5e-5;
  c.threads = 1;
  c.tank.length = lx;
  c.tank.width = ly;
  c.tank.height = lz;
  c.tank.periodic_y = periodic_y;
  return c;
}

// Fluid on the same box, cells as close to `h` as the box allows (a periodic y slab narrower than 2h is one
// cell). Water below z = depth, air above.
inline fluid::FluidConfig box_fluid(double lx, double ly, double lz, double h, fluid::Boundaries bc,
                                    fluid::Phase water, fluid::Phase air, double g = 9.81) {
  fluid::FluidConfig c;
  const int nx = std::max(1, static_cast<int>(std::lround(lx / h)));
  const int ny = std::max(1, static_cast<int>(std::lround(ly / h)));
  const int nz = std::max(1, static_cast<int>(std::lround(lz / h)));
  c.grid = fluid::Grid::box({nx, ny, nz}, {lx, ly, lz});
  c.bc = bc;
  c.water = water;
  c.air = air;
  c.gravity = {0.0, 0.0, -g};
  return c;
}

// Terminal velocity of one sphere in a fluid at rest with the drag law `model` at void fraction alpha_f (1:
// unbounded): beta(v) v = (rho_p - rho_f) V g, solved by bisection.
inline double terminal_velocity(double d, double rho_p, double rho_f, double mu, double g = 9.81,
                                DragModel model = DragModel::di_felice, double alpha_f = 1.0) {
  const double weight = (rho_p - rho_f) * M_PI * d * d * d / 6.0 * g;
  double lo = 0.0, hi = 100.0;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    (drag_coefficient(model, d, rho_f, mu, alpha_f, v).beta * v > weight ? hi : lo) = v;
  }
  return 0.5 * (lo + hi);
}

inline double report(const std::string& what, double reference, double simulated, double tol,
                     const std::string& source) {
  const double err = std::fabs(simulated - reference) / std::fabs(reference);
  std::printf("%-52s reference %.5e  simulated %.5e  rel.err %.2e  (tol %.2g: %s)\n", what.c_str(), reference,
              simulated, err, tol, source.c_str());
  return err;
}

// Grains sinking through the water of an open tank (periodic slab), as a submerged collapse has them.
// Grains sinking through the water of an open tank (periodic slab), as a submerged collapse has them.
struct SinkingGrainsTank {
  static constexpr double L = 0.012, W = 0.002, H = 0.012, h = 0.002, r = 2.5e-4;
  dem::Engine engine;
  fluid::FluidSolver water;
  CfdDemCoupling coupling;

  static dem::ParticleStore grains() {
    dem::ParticleStore p;
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 3; ++k)
        p.add(static_cast<std::uint32_t>(3 * i + k),
              {0.003 + 0.002 * i + 1e-4 * k, 0.001, 0.004 + 0.0018 * k}, r, 2500.0);
    return p;
  }
  static dem::EngineConfig engine_config() {
    const dem::MaterialSet mats = glass_set();
    dem::EngineConfig c = box_engine(L, W, H, true, 1.0);
    c.dt = 0.125 * dem::rayleigh_time(r, mats.grains[0]);
    return c;
  }
  static fluid::FluidSolver fluid() {
    fluid::FluidSolver f(
        box_fluid(L, W, H, h, fluid::Boundaries::open_tank(), {1000.0, 1e-3}, {1.0, 1.8e-5}));
    f.set_alpha1([](double, double, double z) { return z < 0.008 ? 1.0 : 0.0; });
    f.set_hydrostatic_pressure();
    return f;
  }
  explicit SinkingGrainsTank(CouplingConfig cfg = {})
      : engine(engine_config(), glass_set(), grains()), water(fluid()), coupling(engine, water, cfg) {}
};

}  // namespace grainflow::coupling::test
