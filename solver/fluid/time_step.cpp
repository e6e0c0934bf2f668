// Adaptive time step; see time_step.hpp.
#include "grainflow/solver/fluid/time_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "grainflow/solver/fluid/decomposition.hpp"
#include "grainflow/solver/fluid/parallel.hpp"

namespace grainflow::fluid {

TimeStepLimits stable_time_step(const FluidConfig& cfg, const FaceVector& u, const Array3& af,
                                double dt_old) {
  SerialDecomposition dec(cfg.grid, cfg.bc);
  return stable_time_step(cfg, dec, u, af, dt_old);
}

TimeStepLimits stable_time_step(const FluidConfig& cfg, FluidDecomposition& dec, const FaceVector& u,
                                const Array3& af, double dt_old) {
  const Grid& g = cfg.grid;  // the whole grid or the box (the same cell sizes and single-cell directions)
  const Grid& box = dec.grid();
  const int nx = box.n[0], ny = box.n[1], nz = box.n[2];
  const double inf = std::numeric_limits<double>::infinity();
  auto rate = [&](bool flux) {
    return dec.max(deterministic_max(
        nz,
        [&](int k) {
          double m = 0.0;
          for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
              double s = 0.0;
              for (int d = 0; d < 3; ++d) {
                const Array3& f = u.comp[static_cast<std::size_t>(d)];
                std::array<int, 3> P{i, j, k}, Q{i, j, k};
                Q[static_cast<std::size_t>(d)] += 1;
                const double hd = g.h[static_cast<std::size_t>(d)];
                if (flux) {
                  std::array<int, 3> Pm = P, Qp = Q;
                  Pm[static_cast<std::size_t>(d)] -= 1;
                  const double afl = 0.5 * (af.at(P) + af.at(Pm)), afh = 0.5 * (af.at(P) + af.at(Qp));
                  s += (std::max(0.0, afh * f.at(Q)) + std::max(0.0, -afl * f.at(P))) / (hd * af.at(P));
                } else {
                  s += std::max(std::abs(f.at(P)), std::abs(f.at(Q))) / hd;
                }
              }
              m = std::max(m, s);
            }
          return m;
        },
        0.0, box.cells()));
  };
  TimeStepLimits lim;
  const double rc = rate(false), ra = rate(true);
  lim.courant = rc > 0 ? cfg.dt.max_courant / rc : inf;
  lim.alpha = ra > 0 ? cfg.dt.max_alpha_courant / ra : inf;
  const double nu = std::max(cfg.water.mu / cfg.water.rho, cfg.air.mu / cfg.air.rho);
  double inv_h2 = 0.0;
  for (int d = 0; d < 3; ++d)
    if (g.n[static_cast<std::size_t>(d)] > 1 || !cfg.bc.periodic(d))
      inv_h2 += 1.0 / (g.h[static_cast<std::size_t>(d)] * g.h[static_cast<std::size_t>(d)]);
  lim.viscous = nu > 0 ? cfg.dt.viscous_factor / (2.0 * nu * inv_h2) : inf;
  if (cfg.sigma > 0) {
    double hmin = inf;
    for (int d = 0; d < 3; ++d)
      if (g.n[static_cast<std::size_t>(d)] > 1) hmin = std::min(hmin, g.h[static_cast<std::size_t>(d)]);
    const double rho_mean = 0.5 * (cfg.water.rho + cfg.air.rho);
    lim.capillary = cfg.dt.capillary_factor *
                    std::sqrt(rho_mean * hmin * hmin * hmin / (2.0 * std::numbers::pi * cfg.sigma));
  } else {
    lim.capillary = inf;
  }
  const double grow = cfg.dt.max_growth * (dt_old > 0 ? dt_old : cfg.dt.initial_dt / cfg.dt.max_growth);
  lim.growth = grow;
  lim.chosen = std::min({lim.courant, lim.alpha, lim.viscous, lim.capillary, grow, cfg.dt.max_dt});
  return lim;
}

}  // namespace grainflow::fluid
