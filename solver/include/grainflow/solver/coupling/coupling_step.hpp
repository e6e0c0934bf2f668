#pragma once
// The parts of a CFD-DEM coupling step (cfd_dem_coupling.hpp) that one process's CfdDemCoupling and the
// ranks' parallel::DistributedCoupling share: the choice of the step's DEM sub-steps, the landing on an
// output time, the held fluid force of a grain, and the fluid's particle sources from the cell sums.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <numbers>

#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"
#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"

namespace grainflow::coupling {

// DEM sub-steps of the next CFD step (at least one): a fixed coupling interval, or the fluid's stable step
// (Courant, alpha, viscous, capillary, max_dt), its growth limit counted in whole sub-steps, and at most
// half a cell of travel for the fastest grain (`max_grain_speed`, over all grains), capped by max_dt when >
// 0. The same on every rank when the fluid's limits and the speed are over all boxes and grains.
long choose_substeps(const fluid::FluidSolver& fluid, const CouplingConfig& cfg, double dt_dem,
                     double max_grain_speed, double max_dt);

// CFD steps until t_end (to the nearest DEM step): `choose()` gives a step's sub-steps, `step(n)` takes one
// step of n; the last one or two are shortened to land on t_end evenly, and do not shrink the fluid's growth
// reference. keep_going() is asked before each step. Returns the number of steps.
int advance_coupled_to(fluid::FluidSolver& fluid, double dt_dem, double t_end,
                       const std::function<long()>& choose, const std::function<void(long)>& step,
                       const std::function<bool()>& keep_going);

// The held fluid force of grain i (model A): the drag law's beta at the grain's void fraction `alpha`, slip
// and the local water/air mixture, held as the relaxation beta (u_f - v) towards u_f at the grain, and the
// pressure-gradient force -V_p grad P from the kernel-averaged gradient `grad_p`.
template <class Law>
inline void set_held_fluid_force(const Law& law, dem::ParticleStore& p, std::size_t i, double alpha,
                                 const fluid::Vec3& grad_p, const fluid::FluidSolver& fluid) {
  const fluid::Vec3 x{p.x[i], p.y[i], p.z[i]};
  const fluid::Vec3 u = fluid.velocity_at(x);
  const double rho = fluid.density_at(x), mu = fluid.viscosity_at(x);
  const double du[3] = {u[0] - p.vx[i], u[1] - p.vy[i], u[2] - p.vz[i]};
  const double slip = std::sqrt(du[0] * du[0] + du[1] * du[1] + du[2] * du[2]);
  const double r = p.radius[i];
  const DragCoefficient c = law.coefficient(2.0 * r, rho, mu, std::min(alpha, 1.0), slip);
  p.held_beta[i] = c.beta;
  p.held_ux[i] = u[0];
  p.held_uy[i] = u[1];
  p.held_uz[i] = u[2];
  const double vp = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  p.ex[i] = -vp * grad_p[0];
  p.ey[i] = -vp * grad_p[1];
  p.ez[i] = -vp * grad_p[2];
}

// The fluid's particle coefficient K = sum w beta / V_c and explicit source S = -sum w I / (dt V_c) + K u -
// alpha_f G on the box's cells from the cell sums ksum(c, i, j, k) and fsum(c, i, j, k, d) (c the flat
// interior index); `u_before` gets the cell velocities now, the ledger the explicit source.
template <class KSum, class FSum>
void set_particle_sources(fluid::FluidSolver& fluid, const CouplingConfig& cfg, double dt,
                          const std::vector<double>& alpha_f, KSum&& ksum, FSum&& fsum,
                          std::vector<fluid::Vec3>& u_before, MomentumLedger& ledger) {
  const fluid::Grid& g = fluid.grid();
  const double vc = g.cell_volume();
  fluid::Array3& K = fluid.particle_implicit_coefficient();
  auto& S = fluid.particle_explicit_source();
  u_before.resize(static_cast<std::size_t>(g.cells()));
  std::size_t c = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i, ++c) {
        const fluid::Vec3 u = fluid.cell_velocity(i, j, k);
        u_before[c] = u;
        const double kc = ksum(c, i, j, k) / vc;
        K(i, j, k) = kc;
        for (int d = 0; d < 3; ++d) {
          const auto du = static_cast<std::size_t>(d);
          const double source = -fsum(c, i, j, k, d) / (dt * vc);  // minus the drag the grains received
          ledger.drag_source_on_fluid[du] += source * vc * dt;
          S[du](i, j, k) = source + kc * u[du] - alpha_f[c] * cfg.imposed_pressure_gradient[du];
        }
      }
}

// The implicit part's momentum over the step, -K (u^{n+1} - u^n) V_c dt, into the ledger.
template <class KSum>
void add_implicit_correction(const fluid::FluidSolver& fluid, double dt, KSum&& ksum,
                             const std::vector<fluid::Vec3>& u_before, MomentumLedger& ledger) {
  const fluid::Grid& g = fluid.grid();
  const double vc = g.cell_volume();
  std::size_t c = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i, ++c) {
        const fluid::Vec3 u = fluid.cell_velocity(i, j, k);
        for (std::size_t d = 0; d < 3; ++d)
          ledger.implicit_correction[d] += -(ksum(c, i, j, k) / vc) * (u[d] - u_before[c][d]) * vc * dt;
      }
}

}  // namespace grainflow::coupling
