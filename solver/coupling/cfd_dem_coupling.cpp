#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <omp.h>

#include "grainflow/solver/coupling/coupling_step.hpp"
#include "grainflow/solver/coupling/drag_models.hpp"

namespace grainflow::coupling {

namespace {

using Clock = std::chrono::steady_clock;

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
      set_held_fluid_force(law, p, i, alpha, gp, fluid_);
    }
  });
}

long CfdDemCoupling::choose_substeps(double max_dt) const {
  const bool adaptive = cfg_.coupling_interval <= 0.0;
  return coupling::choose_substeps(fluid_, cfg_, engine_.config().dt, adaptive ? engine_.max_speed() : 0.0,
                                   max_dt);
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
  const auto cells = static_cast<std::size_t>(fluid_.grid().cells());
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
  std::vector<fluid::Vec3> u_before;
  const auto k_of = [&](std::size_t c, int, int, int) { return ksum[c]; };
  set_particle_sources(
      fluid_, cfg_, rep.dt, alpha_f_, k_of,
      [&](std::size_t c, int, int, int, int d) { return fsum[c][static_cast<std::size_t>(d)]; }, u_before,
      ledger_);
  cost_.forces_s += seconds_since(t0);

  // 3. VOF + PISO with alpha_f^{n+1}.
  t0 = Clock::now();
  fluid_.set_void_fraction(af_field_);
  rep.fluid = fluid_.step(rep.dt);
  cost_.fluid_s += seconds_since(t0);

  // 4. Fluid -> grains.
  t0 = Clock::now();
  add_implicit_correction(fluid_, rep.dt, k_of, u_before, ledger_);
  update_grain_forces();
  cost_.forces_s += seconds_since(t0);
  return rep;
}

int CfdDemCoupling::advance_to(double t_end, double max_dt, const std::function<bool()>& keep_going) {
  return advance_coupled_to(
      fluid_, engine_.config().dt, t_end, [&] { return choose_substeps(max_dt); },
      [&](long n) { step_substeps(n); }, keep_going);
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
