#include "grainflow/solver/coupling/coupling_step.hpp"

#include <limits>

namespace grainflow::coupling {

namespace {

// A whole number of DEM sub-steps held in a double (>= 0) as a long. Counts of 1e15 and more (far past any
// run) give `cap` instead of an overflowing conversion.
long whole_steps(double n, long cap) {
  return n >= 1e15 ? cap : static_cast<long>(n);
}

}  // namespace

long choose_substeps(const fluid::FluidSolver& fluid, const CouplingConfig& cfg, double dt_dem,
                     double max_grain_speed, double max_dt) {
  double target = cfg.coupling_interval;
  long growth_cap = std::numeric_limits<long>::max();
  if (target <= 0.0) {
    const fluid::TimeStepLimits lim = fluid.suggest_time_step();
    target = std::min({lim.courant, lim.alpha, lim.viscous, lim.capillary, fluid.config().dt.max_dt});
    // The growth limit dt <= growth dt_old counts whole sub-steps: n <= max(n_old + 1, floor(growth n_old)).
    // Rounding growth x dt_old down to whole sub-steps instead would keep a step of one sub-step at one
    // sub-step for ever (1.2 x 1 floors to 1).
    const double growth = fluid.config().dt.max_growth;
    if (fluid.last_dt() > 0.0) {
      const long n_old = std::max(1L, std::lround(fluid.last_dt() / dt_dem));
      growth_cap = std::max(n_old + (growth > 1.0 ? 1 : 0),
                            static_cast<long>(std::floor(growth * static_cast<double>(n_old))));
    } else {
      target = std::min(target, lim.growth);  // first step: the fluid's initial_dt
    }
    // Grains move at most half a cell per coupling step, so the void fraction changes smoothly.
    const fluid::Grid& g = fluid.grid();
    double hmin = INFINITY;
    for (std::size_t d = 0; d < 3; ++d)
      if (g.n[d] > 1) hmin = std::min(hmin, g.h[d]);
    if (max_grain_speed > 0.0 && std::isfinite(hmin)) target = std::min(target, 0.5 * hmin / max_grain_speed);
  }
  if (max_dt > 0.0) target = std::min(target, max_dt);
  const double n = std::max(1.0, std::floor(target / dt_dem * (1.0 + 1e-12)));
  return std::min(growth_cap, whole_steps(n, growth_cap));
}

int advance_coupled_to(fluid::FluidSolver& fluid, double dt_dem, double t_end,
                       const std::function<long()>& choose, const std::function<void(long)>& step,
                       const std::function<bool()>& keep_going) {
  int steps = 0;
  for (;;) {
    const double left_steps = std::round((t_end - fluid.time()) / dt_dem);
    if (left_steps < 1.0) break;
    if (keep_going && !keep_going()) break;
    const long chosen = choose();
    const long left = whole_steps(left_steps, std::numeric_limits<long>::max());
    // Land on t_end in one step, or in two near-equal ones, never with a sliver: a step much shorter than
    // the one before it makes the pressure absorb the jump of the flux in 1/dt (the pressure-correction
    // scale is rho_f / dt), and the grains then hold that spike as their force for the whole next step. On
    // the tiny S1 a one-sub-step landing step raised the largest pressure force from 1 to 18 m g and the
    // run blew up within four such landings.
    const long n = chosen >= left ? left : (2 * chosen > left ? (left + 1) / 2 : chosen);
    const double growth_reference = fluid.last_dt();
    step(n);
    // A step shortened to land does not shrink the next one (as FluidSolver::advance_to).
    if (n < chosen && growth_reference > 0.0)
      fluid.set_growth_reference(std::max(fluid.last_dt(), growth_reference));
    ++steps;
  }
  return steps;
}

}  // namespace grainflow::coupling
