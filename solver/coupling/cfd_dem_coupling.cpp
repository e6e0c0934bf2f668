#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <omp.h>

#include "grainflow/solver/coupling/drag_models.hpp"

namespace grainflow::coupling {

namespace {

using Clock = std::chrono::steady_clock;

// A whole number of DEM sub-steps held in a double (>= 0) as a long. Counts of 1e15 and more (far past any
// run) give `cap` instead of an overflowing conversion.
long whole_steps(double n, long cap) {
  return n >= 1e15 ? cap : static_cast<long>(n);
}
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double sphere_volume(double r) {
  return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

}  // namespace

CfdDemCoupling::CfdDemCoupling(dem::Engine& engine, fluid::FluidSolver& fluid, CouplingConfig cfg)
    : engine_(engine), fluid_(fluid), cfg_(cfg), af_field_(fluid.void_fraction()) {
  if (!(cfg_.alpha_min > 0.0 && cfg_.alpha_min < 1.0))
    throw std::invalid_argument("coupling: alpha_min must lie in (0, 1)");
  if (!(cfg_.coupling_interval >= 0.0))
    throw std::invalid_argument("coupling: coupling_interval must be >= 0 s");
  const fluid::Grid& g = fluid_.grid();
  const dem::TankConfig& tank = engine_.config().tank;
  const double extent[3] = {tank.length, tank.width, tank.height};
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    const double len = g.n[du] * g.h[du];
    if (std::abs(g.origin[du]) > 1e-12 || std::abs(len - extent[d]) > 1e-9 * std::max(1.0, extent[d])) {
      std::ostringstream s;
      s << "coupling: the fluid grid spans [" << g.origin[du] << ", " << g.origin[du] + len
        << "] m along axis " << d << " but the DEM tank spans [0, " << extent[d] << "] m";
      throw std::invalid_argument(s.str());
    }
  }
  if (tank.periodic_y != fluid_.config().bc.periodic(1))
    throw std::invalid_argument("coupling: the DEM tank and the fluid must agree on periodicity in y");
  engine_.particles().enable_held_force();
  initialize();
}

void CfdDemCoupling::map_grains() {
  const fluid::Grid& g = fluid_.grid();
  map_ = map_grains_to_cells(g, fluid_.config().bc, engine_.particles());
  vf_stats_ = void_fraction_field(map_, engine_.particles(), g, cfg_.alpha_min, alpha_f_);
  std::size_t c = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) af_field_(i, j, k) = alpha_f_[c++];
}

void CfdDemCoupling::initialize() {
  map_grains();
  fluid_.set_void_fraction_now(af_field_);
  update_grain_forces();
}

double CfdDemCoupling::void_fraction_at_grain(std::size_t slot) const {
  double a = 0.0;
  for (std::uint32_t e = map_.offset[slot]; e < map_.offset[slot + 1]; ++e)
    a += map_.weight[e] * alpha_f_[map_.cell[e]];
  return a;
}

void CfdDemCoupling::update_grain_forces() {
  const fluid::Grid& g = fluid_.grid();
  // Cell pressure gradients once (total grad P = grad P_m + (g.X) grad rho + rho g), plus the imposed one.
  const std::size_t cells = static_cast<std::size_t>(g.cells());
  std::vector<fluid::Vec3> grad(cells);
  {
    std::size_t c = 0;
    for (int k = 0; k < g.n[2]; ++k)
      for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i) {
          fluid::Vec3 v = fluid_.cell_pressure_gradient(i, j, k);
          for (int d = 0; d < 3; ++d) v[d] += cfg_.imposed_pressure_gradient[d];
          grad[c++] = v;
        }
  }
  dem::ParticleStore& p = engine_.particles();
  const long n = static_cast<long>(p.size());
  const int threads = engine_.config().threads > 0 ? engine_.config().threads : omp_get_max_threads();
  // The drag law is the only part that depends on the model: chosen here, once, the loop compiled per law.
  with_drag_model(cfg_.drag_model, [&](auto law) {
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      double alpha = 0.0;
      fluid::Vec3 gp{0.0, 0.0, 0.0};
      for (std::uint32_t e = map_.offset[i]; e < map_.offset[i + 1]; ++e) {
        const double w = map_.weight[e];
        alpha += w * alpha_f_[map_.cell[e]];
        const fluid::Vec3& gc = grad[map_.cell[e]];
        for (int d = 0; d < 3; ++d) gp[d] += w * gc[d];
      }
      const fluid::Vec3 x{p.x[i], p.y[i], p.z[i]};
      const fluid::Vec3 u = fluid_.velocity_at(x);
      const double rho = fluid_.density_at(x), mu = fluid_.viscosity_at(x);
      const double du[3] = {u[0] - p.vx[i], u[1] - p.vy[i], u[2] - p.vz[i]};
      const double slip = std::sqrt(du[0] * du[0] + du[1] * du[1] + du[2] * du[2]);
      const double r = p.radius[i];
      const DragCoefficient c = law.coefficient(2.0 * r, rho, mu, std::min(alpha, 1.0), slip);
      // The drag, held by the engine as the linear relaxation beta (u_f - v) towards the fluid velocity.
      p.held_beta[i] = c.beta;
      p.held_ux[i] = u[0];
      p.held_uy[i] = u[1];
      p.held_uz[i] = u[2];
      // Pressure-gradient force -V_p grad P (model A; includes the buoyancy through the hydrostatic part).
      const double vp = sphere_volume(r);
      p.ex[i] = -vp * gp[0];
      p.ey[i] = -vp * gp[1];
      p.ez[i] = -vp * gp[2];
    }
  });
}

long CfdDemCoupling::choose_substeps(double max_dt) const {
  const double dt_dem = engine_.config().dt;
  double target = cfg_.coupling_interval;
  long growth_cap = std::numeric_limits<long>::max();
  if (target <= 0.0) {
    const fluid::TimeStepLimits lim = fluid_.suggest_time_step();
    target = std::min({lim.courant, lim.alpha, lim.viscous, lim.capillary, fluid_.config().dt.max_dt});
    // The growth limit dt <= growth dt_old counts whole sub-steps: n <= max(n_old + 1, floor(growth n_old)).
    // Rounding growth x dt_old down to whole sub-steps instead would keep a step of one sub-step at one
    // sub-step for ever (1.2 x 1 floors to 1).
    const double growth = fluid_.config().dt.max_growth;
    if (fluid_.last_dt() > 0.0) {
      const long n_old = std::max(1L, std::lround(fluid_.last_dt() / dt_dem));
      growth_cap = std::max(n_old + (growth > 1.0 ? 1 : 0),
                            static_cast<long>(std::floor(growth * static_cast<double>(n_old))));
    } else {
      target = std::min(target, lim.growth);  // first step: the fluid's initial_dt
    }
    // Grains move at most half a cell per coupling step, so the void fraction changes smoothly.
    const fluid::Grid& g = fluid_.grid();
    double hmin = INFINITY;
    for (int d = 0; d < 3; ++d)
      if (g.n[static_cast<std::size_t>(d)] > 1) hmin = std::min(hmin, g.h[static_cast<std::size_t>(d)]);
    const double vmax = engine_.max_speed();
    if (vmax > 0.0 && std::isfinite(hmin)) target = std::min(target, 0.5 * hmin / vmax);
  }
  if (max_dt > 0.0) target = std::min(target, max_dt);
  const double n = std::max(1.0, std::floor(target / dt_dem * (1.0 + 1e-12)));
  return std::min(growth_cap, whole_steps(n, growth_cap));
}

CouplingStepReport CfdDemCoupling::step(double max_dt) {
  return step_substeps(choose_substeps(max_dt));
}

CouplingStepReport CfdDemCoupling::step_substeps(long substeps) {
  CouplingStepReport rep;
  rep.substeps = static_cast<int>(substeps);
  rep.dt = static_cast<double>(substeps) * engine_.config().dt;
  dem::ParticleStore& p = engine_.particles();

  // 1. DEM sub-steps with the held fluid forces.
  auto t0 = Clock::now();
  for (std::size_t i = 0; i < p.size(); ++i) {
    ledger_.pressure_on_grains[0] += p.ex[i] * rep.dt;
    ledger_.pressure_on_grains[1] += p.ey[i] * rep.dt;
    ledger_.pressure_on_grains[2] += p.ez[i] * rep.dt;
  }
  if (cfg_.move_grains) {
    engine_.run(static_cast<std::uint64_t>(std::max(rep.substeps, 0)));
  } else {
    for (std::size_t i = 0; i < p.size(); ++i) {  // fixed grains: v = 0 throughout the step
      p.held_impulse_x[i] += p.held_beta[i] * p.held_ux[i] * rep.dt;
      p.held_impulse_y[i] += p.held_beta[i] * p.held_uy[i] * rep.dt;
      p.held_impulse_z[i] += p.held_beta[i] * p.held_uz[i] * rep.dt;
    }
    engine_.set_time(engine_.time() + rep.dt);
  }
  cost_.dem_s += seconds_since(t0);

  // 2. Grains -> fluid: void fraction at the new positions, drag source with the same weights.
  t0 = Clock::now();
  map_grains();
  rep.void_fraction = vf_stats_;
  cost_.void_fraction_s += seconds_since(t0);

  t0 = Clock::now();
  const fluid::Grid& g = fluid_.grid();
  const double vc = g.cell_volume();
  const std::size_t cells = static_cast<std::size_t>(g.cells());
  std::vector<double> ksum(cells, 0.0);
  std::vector<fluid::Vec3> fsum(cells, fluid::Vec3{0.0, 0.0, 0.0});
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double imp[3] = {p.held_impulse_x[i], p.held_impulse_y[i], p.held_impulse_z[i]};
    for (int d = 0; d < 3; ++d) ledger_.drag_on_grains[d] += imp[d];
    for (std::uint32_t e = map_.offset[i]; e < map_.offset[i + 1]; ++e) {
      const double w = map_.weight[e];
      const std::uint32_t c = map_.cell[e];
      ksum[c] += w * p.held_beta[i];
      for (int d = 0; d < 3; ++d) fsum[c][d] += w * imp[d];
    }
    p.held_impulse_x[i] = p.held_impulse_y[i] = p.held_impulse_z[i] = 0.0;
  }
  fluid::Array3& K = fluid_.particle_implicit_coefficient();
  auto& S = fluid_.particle_explicit_source();
  std::vector<fluid::Vec3> u_before(cells);
  {
    std::size_t c = 0;
    for (int k = 0; k < g.n[2]; ++k)
      for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i, ++c) {
          const fluid::Vec3 u = fluid_.cell_velocity(i, j, k);
          u_before[c] = u;
          const double kc = ksum[c] / vc;
          K(i, j, k) = kc;
          for (int d = 0; d < 3; ++d) {
            const double source = -fsum[c][d] / (rep.dt * vc);  // minus the drag the grains received
            ledger_.drag_source_on_fluid[d] += source * vc * rep.dt;
            S[static_cast<std::size_t>(d)](i, j, k) =
                source + kc * u[d] - alpha_f_[c] * cfg_.imposed_pressure_gradient[d];
          }
        }
  }
  cost_.forces_s += seconds_since(t0);

  // 3. VOF + PISO with alpha_f^{n+1}.
  t0 = Clock::now();
  fluid_.set_void_fraction(af_field_);
  rep.fluid = fluid_.step(rep.dt);
  cost_.fluid_s += seconds_since(t0);

  // 4. Fluid -> grains.
  t0 = Clock::now();
  {
    std::size_t c = 0;
    for (int k = 0; k < g.n[2]; ++k)
      for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i, ++c) {
          const fluid::Vec3 u = fluid_.cell_velocity(i, j, k);
          for (int d = 0; d < 3; ++d)
            ledger_.implicit_correction[d] += -(ksum[c] / vc) * (u[d] - u_before[c][d]) * vc * rep.dt;
        }
  }
  update_grain_forces();
  cost_.forces_s += seconds_since(t0);
  return rep;
}

int CfdDemCoupling::advance_to(double t_end, double max_dt, const std::function<bool()>& keep_going) {
  int steps = 0;
  const double dt_dem = engine_.config().dt;
  for (;;) {
    const double left_steps = std::round((t_end - time()) / dt_dem);
    if (left_steps < 1.0) break;
    if (keep_going && !keep_going()) break;
    const long chosen = choose_substeps(max_dt);
    const long left = whole_steps(left_steps, std::numeric_limits<long>::max());
    // Land on t_end in one step, or in two near-equal ones, never with a sliver: a step much shorter than
    // the one before it makes the pressure absorb the jump of the flux in 1/dt (the pressure-correction
    // scale is rho_f / dt), and the grains then hold that spike as their force for the whole next step. On
    // the tiny S1 a one-sub-step landing step raised the largest pressure force from 1 to 18 m g and the
    // run blew up within four such landings.
    const long n = chosen >= left ? left : (2 * chosen > left ? (left + 1) / 2 : chosen);
    const double growth_reference = fluid_.last_dt();
    step_substeps(n);
    // A step shortened to land does not shrink the next one (as FluidSolver::advance_to).
    if (n < chosen && growth_reference > 0.0)
      fluid_.set_growth_reference(std::max(fluid_.last_dt(), growth_reference));
    ++steps;
  }
  return steps;
}

double relaxation_time(const dem::ParticleStore& p, double mu) {
  double tau = INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = 2.0 * p.radius[i];
    const double rho_p = p.mass[i] / sphere_volume(p.radius[i]);
    tau = std::min(tau, rho_p * d * d / (18.0 * mu));
  }
  return tau;
}

double CfdDemCoupling::relaxation_time() const {
  return coupling::relaxation_time(engine_.particles(), fluid_.config().water.mu);
}

std::vector<std::string> CfdDemCoupling::warnings() const {
  return coupling_warnings(engine_.particles(), fluid_.grid(), fluid_.config(), cfg_, engine_.config().dt);
}

std::vector<std::string> coupling_warnings(const dem::ParticleStore& p, const fluid::Grid& g,
                                           const fluid::FluidConfig& fluid, const CouplingConfig& cfg,
                                           double dt) {
  std::vector<std::string> w;
  if (p.size() == 0) return w;
  double dmax = 0.0;
  for (double r : p.radius) dmax = std::max(dmax, 2.0 * r);
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    if (g.n[du] > 1 && g.h[du] < 3.0 * dmax) {
      std::ostringstream s;
      s << "CFD cell size " << g.h[du] << " m along axis " << d << " is " << g.h[du] / dmax
        << " grain diameters; unresolved CFD-DEM wants cells of at least 3 d (the void fraction and the drag "
           "of a grain then spread over fewer, fuller cells)";
      w.push_back(s.str());
    }
  }
  const double tau = relaxation_time(p, fluid.water.mu);
  const double dt_cfd = cfg.coupling_interval > 0.0 ? cfg.coupling_interval : fluid.dt.max_dt;
  if (dt_cfd > tau) {
    std::ostringstream s;
    s << "coupling interval up to " << dt_cfd
      << " s exceeds the particle relaxation time rho_p d^2/(18 mu) = " << tau
      << " s (the drag is re-evaluated every DEM step, but the fluid sees the grains only once per "
      << "coupling step)";
    w.push_back(s.str());
  }
  // Explicit drag in the DEM step: stable for beta dt / m < 2; warn beyond 0.5 (the run's law at zero slip
  // and alpha_min).
  double ratio = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const DragCoefficient c = drag_coefficient(cfg.drag_model, 2.0 * p.radius[i], fluid.water.rho,
                                               fluid.water.mu, cfg.alpha_min, 0.0);
    ratio = std::max(ratio, c.beta * dt * p.inv_mass[i]);
  }
  if (ratio > 0.5) {
    std::ostringstream s;
    s << "DEM step " << dt << " s is " << ratio
      << " x the drag relaxation time m/beta of the smallest grain in "
      << "the densest bed (explicit drag needs < 2; keep it below 0.5)";
    w.push_back(s.str());
  }
  return w;
}

}  // namespace grainflow::coupling
