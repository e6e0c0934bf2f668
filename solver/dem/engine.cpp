#include "grainflow/solver/dem/engine.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <type_traits>

#include <omp.h>

#include "force_loop/kick_drift.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/dem/integrator.hpp"

namespace grainflow::dem {

std::string LostParticleEvent::message() const {
  std::ostringstream s;
  s << "particle " << id << " left the domain at t = " << time << " s, position (" << position.x << ", "
    << position.y << ", " << position.z << ") m: " << cause;
  return s.str();
}

double rayleigh_time(double radius, const Material& m) {
  // T_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766),  G = Y / (2 (1 + nu))
  const double g = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(m.density / g) / (0.1631 * m.poisson_ratio + 0.8766);
}

Preflight preflight(const EngineConfig& cfg, const MaterialSet& mats, const ParticleStore& p) {
  Preflight pf;
  auto err = [&pf](const std::string& s) { pf.errors.push_back(s); };
  try {
    mats.validate();
  } catch (const std::exception& e) {
    err(e.what());
  }
  if (!(cfg.dt > 0.0)) err("dt must be > 0 s");
  if (!(cfg.skin >= 0.0)) err("skin must be >= 0 m");
  if (!(cfg.min_cell_size >= 0.0)) err("min_cell_size must be >= 0 m");
  if (!(cfg.tank.length > 0.0 && cfg.tank.width > 0.0 && cfg.tank.height > 0.0))
    err("tank length, width and height must be > 0 m");
  if (cfg.reorder_every < 0) err("reorder_every must be >= 0");
  if (cfg.gate.mode != GateMode::absent) {
    if (!(cfg.gate.thickness > 0.0)) err("gate thickness must be > 0 m");
    if (cfg.gate.mode == GateMode::lifting && !(cfg.gate.lift_speed > 0.0))
      err("gate lift speed must be > 0 m/s");
  }
  double rmin = INFINITY, rmax = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    rmin = std::min(rmin, p.radius[i]);
    rmax = std::max(rmax, p.radius[i]);
    if (p.type[i] >= mats.grains.size()) {
      err("particle " + std::to_string(p.id[i]) + " has material type " + std::to_string(p.type[i]) +
          " but only " + std::to_string(mats.grains.size()) + " grain materials are defined");
      break;
    }
  }
  if (p.size() > 0 && cfg.tank.periodic_y && 2.0 * rmax + cfg.skin >= 0.5 * cfg.tank.width)
    err("periodic width " + std::to_string(cfg.tank.width) +
        " m must exceed twice the cutoff (d_max + skin = " + std::to_string(2.0 * rmax + cfg.skin) + " m)");
  if (p.size() > 0 && pf.errors.empty()) {
    double tr = INFINITY;
    for (std::size_t i = 0; i < p.size(); ++i)
      tr = std::min(tr, rayleigh_time(p.radius[i], mats.grains[p.type[i]]));
    pf.rayleigh_time = tr;
    pf.dt_fraction = cfg.dt / tr;
    std::ostringstream s;
    s << "dt = " << cfg.dt << " s is " << 100.0 * pf.dt_fraction << "% of the Rayleigh time " << tr << " s";
    if (pf.dt_fraction > 1.0)
      err(s.str() + " (must be < 100%; keep it below 20%)");
    else if (pf.dt_fraction > 0.2)
      pf.warnings.push_back(s.str() + " (> 20%)");
  }
  return pf;
}

EngineConfig resolve_time_step(EngineConfig cfg, const MaterialSet& mats, const ParticleStore& p) {
  if (cfg.dt_rayleigh_fraction <= 0.0) return cfg;
  if (p.size() == 0) throw std::invalid_argument("dt_rayleigh_fraction needs at least one grain");
  mats.validate();
  double tr = INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.type[i] >= mats.grains.size())
      throw std::invalid_argument("particle with an undefined material type");
    tr = std::min(tr, rayleigh_time(p.radius[i], mats.grains[p.type[i]]));
  }
  cfg.dt = cfg.dt_rayleigh_fraction * tr;
  return cfg;
}

Engine::Engine(const EngineConfig& cfg, const MaterialSet& mats, ParticleStore particles,
               std::vector<std::uint8_t> ghost_by_slot)
    : cfg_(resolve_time_step(cfg, mats, particles)), mats_(mats), p_(std::move(particles)), gate_(cfg.gate) {
  set_up();
  set_ghost_grains(std::move(ghost_by_slot));
  rebuild(cfg_.reorder_every > 0);
  if (rolling_) enable_rolling_history();
  compute_forces_setup_ = true;
  compute_forces();
  compute_forces_setup_ = false;
}

namespace {
EngineConfig with_state_dt(EngineConfig cfg, double dt) {
  cfg.dt = dt;
  cfg.dt_rayleigh_fraction = 0.0;
  return cfg;
}
}  // namespace

Engine::Engine(const EngineConfig& cfg, const MaterialSet& mats, const EngineState& state)
    : cfg_(with_state_dt(cfg, state.dt)), mats_(mats), p_(state.particles), gate_(cfg.gate) {
  set_up();
  restore_state(state);
  if (rolling_) enable_rolling_history();
}

void Engine::set_up() {
  nl_.set_chunks_on_cell_slices(cfg_.chunks_on_cell_slices);
  preflight_ = preflight(cfg_, mats_, p_);
  if (!preflight_.errors.empty()) {
    std::string all = "DEM engine: invalid settings:";
    for (const auto& e : preflight_.errors) all += "\n  - " + e;
    throw std::invalid_argument(all);
  }
  table_ = PairTable(mats_);
  rolling_ = table_.any_rolling_friction();
  planes_ = tank_planes(cfg_.tank);
  wall_slots_ = planes_.size() + 1;
  wall_shear_.assign(p_.size() * wall_slots_, ShearHistory{});
  if (wall_slots_ > 8) throw std::logic_error("DEM engine: more than 8 wall slots per grain");
  wall_held_.assign(p_.size(), 0);
  double rmax = 0.0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  grid_ = CellGrid(cfg_.tank, std::max({2.0 * rmax + cfg_.skin, cfg_.min_cell_size, 1e-12}));
  check_domain();
}

int Engine::threads() const {
  return cfg_.threads > 0 ? cfg_.threads : omp_get_max_threads();
}

void Engine::set_materials(const MaterialSet& mats) {
  table_ = PairTable(mats);
  mats_ = mats;
  rolling_ = table_.any_rolling_friction();
  if (rolling_) enable_rolling_history();
}

void Engine::enable_rolling_history() {
  if (wall_roll_.size() != wall_shear_.size()) wall_roll_.assign(wall_shear_.size(), RollHistory{});
  nl_.enable_rolling_history();
}

void Engine::set_gate(const GateConfig& gate) {
  cfg_.gate = gate;
  gate_ = Gate(gate);
}

void Engine::mark_held_walls() {
  wall_held_.assign(p_.size(), 0);
  for (std::size_t i = 0; i < p_.size(); ++i)
    for (std::size_t s = 0; s < wall_slots_; ++s) {
      const std::size_t k = i * wall_slots_ + s;
      if (!wall_shear_[k].empty() || (!wall_roll_.empty() && !wall_roll_[k].empty()))
        wall_held_[i] |= static_cast<std::uint8_t>(1U << s);
    }
}

ContactHistory Engine::wall_history(std::uint32_t pid, std::size_t plane) const {
  const std::size_t k = p_.slot_of(pid) * wall_slots_ + plane;
  return combine_history(wall_history_view(), k);
}

std::vector<std::string> Engine::warnings() const {
  std::vector<std::string> w = preflight_.warnings;
  if (stats_.max_overlap_ratio > 0.01) {
    std::ostringstream s;
    s << "max overlap reached " << 100.0 * stats_.max_overlap_ratio << "% of the grain diameter (> 1%)";
    w.push_back(s.str());
  }
  return w;
}

void Engine::check_domain() {
  const TankConfig& t = cfg_.tank;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double x = p_.x[i], y = p_.y[i], z = p_.z[i];
    std::string cause;
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(p_.vx[i]) ||
        !std::isfinite(p_.vy[i]) || !std::isfinite(p_.vz[i]))
      cause = "non-finite position or velocity (time step too large?)";
    else if (z < 0.0)
      cause = "below the floor (z < 0)";
    else if (z > t.height)
      cause = "above the tracked height (z > " + std::to_string(t.height) + " m)";
    else if (x < 0.0 || x > t.length)
      cause = "outside the tank in x (0 <= x <= " + std::to_string(t.length) + " m)";
    else if (!t.periodic_y && (y < 0.0 || y > t.width))
      cause = "outside the side walls (0 <= y <= " + std::to_string(t.width) + " m)";
    if (!cause.empty()) throw ParticleLostError(LostParticleEvent{p_.id[i], {x, y, z}, time_, cause});
  }
}

void Engine::set_ghost_grains(std::vector<std::uint8_t> by_slot) {
  if (!by_slot.empty() && by_slot.size() != p_.size())
    throw std::invalid_argument("DEM engine: " + std::to_string(by_slot.size()) + " ghost flags for " +
                                std::to_string(p_.size()) + " grains");
  ghost_ = std::move(by_slot);
}

void Engine::rebuild(bool reorder) {
  std::vector<std::uint32_t> order;
  if (reorder) {
    order = grid_.sorted_order(p_, cfg_.reorder_ids_within_cells);
    p_.permute(order);
    // In place, by cycles: new group k = old group order[k] (groups of wall_slots_ histories); one bit per
    // grain instead of a second copy of the wall histories.
    std::vector<bool> done(order.size(), false);
    auto permute_walls = [&](auto& hist) {
      using T = typename std::remove_reference_t<decltype(hist)>::value_type;
      const std::size_t g = wall_slots_;
      std::vector<T> saved(g);
      std::fill(done.begin(), done.end(), false);
      for (std::size_t start = 0; start < order.size(); ++start) {
        if (done[start]) continue;
        std::copy_n(hist.begin() + static_cast<std::ptrdiff_t>(start * g), g, saved.begin());
        std::size_t k = start;
        for (;;) {
          done[k] = true;
          const std::size_t src = order[k];
          if (src == start) break;
          std::copy_n(hist.begin() + static_cast<std::ptrdiff_t>(src * g), g,
                      hist.begin() + static_cast<std::ptrdiff_t>(k * g));
          k = src;
        }
        std::copy_n(saved.begin(), g, hist.begin() + static_cast<std::ptrdiff_t>(k * g));
      }
    };
    permute_walls(wall_shear_);
    if (!wall_roll_.empty()) permute_walls(wall_roll_);
    std::vector<std::uint8_t> held(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) held[k] = wall_held_[order[k]];
    wall_held_.swap(held);
    if (!ghost_.empty()) {
      for (std::size_t k = 0; k < order.size(); ++k) held[k] = ghost_[order[k]];
      ghost_.swap(held);
    }
    ++stats_.reorders;
    builds_since_reorder_ = 0;
  }
  nl_.build(p_, cfg_.tank, grid_, cfg_.skin, threads(), order, ghost_.empty() ? nullptr : ghost_.data());
  if (reorder) last_reorder_.swap(order);
  x0_ = p_.x;
  y0_ = p_.y;
  z0_ = p_.z;
  ++stats_.rebuilds;
  ++builds_since_reorder_;
  force_rebuild_ = false;
}

void Engine::step() {
  run(1);
}

// Velocity Verlet as LIGGGHTS fix nve/sphere (integrator.hpp): kick, drift, (rebuild), forces, kick. Within
// run(), the closing kick of one step and the opening kick and drift of the next are one pass over the
// grains, and that pass runs inside the force loop (force_schedule.cpp, `drift_next`): a chunk of grains is
// kicked and drifted as soon as its forces are complete, while its arrays are still in cache, and its body
// forces for the next step are set there too. Each grain takes the same additions in the same order as in
// separate passes, so the state is bitwise the same. run() ends with the last closing kick.
void Engine::run(std::uint64_t steps) {
  if (steps == 0) return;
  // Only a fused drift within this run() may have set them: not one in a run() an exception cut short, and
  // not before a restore_state() (the one place that reads the flag is this run()'s force loop).
  body_forces_set_ = false;
  kick_drift();
  for (std::uint64_t s = 0; s < steps; ++s) finish_step(s + 1 < steps);
  const double half = 0.5 * cfg_.dt;
  const std::size_t n = p_.size();
#pragma omp parallel for simd schedule(static) num_threads(threads())
  for (std::size_t i = 0; i < n; ++i) kick(p_, i, half);
}

void Engine::kick_drift() {
  const std::size_t n = p_.size();
  double max_d2 = 0.0;
  unsigned lost = 0;
  // A fixed cut of [0, n) per thread; max and | are exact in any order.
  const force_loop::KickDrift pass = kick_drift_pass();
#pragma omp parallel num_threads(threads()) reduction(max : max_d2) reduction(| : lost)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    if (cfg_.tank.periodic_y)
      pass.range<false, true, false>(n * t / nt, n * (t + 1) / nt, max_d2, lost);
    else
      pass.range<false, false, false>(n * t / nt, n * (t + 1) / nt, max_d2, lost);
  }
  end_drift(max_d2, lost);
}

void Engine::end_drift(double max_d2, unsigned lost) {
  time_ += cfg_.dt;
  if (lost != 0U) check_domain();  // throws ParticleLostError naming the first lost grain
  max_displacement_sq_ = max_d2;
}

void Engine::finish_step(bool drift_next) {
  const double half_skin = 0.5 * cfg_.skin;
  if (force_rebuild_ || max_displacement_sq_ > half_skin * half_skin) {
    const bool reorder =
        force_rebuild_ ||
        (cfg_.reorder_every > 0 && builds_since_reorder_ >= static_cast<std::uint64_t>(cfg_.reorder_every));
    rebuild(reorder);
  }
  double max_d2 = 0.0;
  unsigned lost = 0;
  compute_forces(drift_next, max_d2, lost);
  ++stats_.steps;
  if (drift_next) end_drift(max_d2, lost);
}

namespace {
constexpr std::size_t kBlock = 1024;
template <class F>
double block_sum(std::size_t n, int threads, F term) {
  const std::size_t nb = (n + kBlock - 1) / kBlock;
  std::vector<double> part(nb, 0.0);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t b = 0; b < nb; ++b) {
    double s = 0.0;
    const std::size_t e = std::min(n, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < e; ++i) s += term(i);
    part[b] = s;
  }
  double total = 0.0;
  for (double s : part) total += s;  // fixed order: identical for any thread count
  return total;
}
}  // namespace

double Engine::kinetic_energy() const {
  return block_sum(p_.size(), threads(), [this](std::size_t i) {
    const double v2 = p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
    const double w2 = p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i];
    return 0.5 * p_.mass[i] * v2 + 0.5 * w2 / p_.inv_inertia[i];
  });
}

double Engine::max_speed() const {
  double m = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    m = std::max(m, p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
  return std::sqrt(m);
}

std::size_t Engine::grains_faster_than(double speed) const {
  std::size_t n = 0;
  const double s2 = speed * speed;
  for (std::size_t i = 0; i < p_.size(); ++i)
    n += p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i] >= s2 ? 1 : 0;
  return n;
}

Vec3 Engine::momentum() const {
  const int nt = threads();
  return {block_sum(p_.size(), nt, [this](std::size_t i) { return p_.mass[i] * p_.vx[i]; }),
          block_sum(p_.size(), nt, [this](std::size_t i) { return p_.mass[i] * p_.vy[i]; }),
          block_sum(p_.size(), nt, [this](std::size_t i) { return p_.mass[i] * p_.vz[i]; })};
}

std::size_t Engine::memory_bytes() const {
  std::size_t b = 0;
  for (const auto* v :
       {&p_.x,      &p_.y,    &p_.z,        &p_.vx,          &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz,
        &p_.fx,     &p_.fy,   &p_.fz,       &p_.tx,          &p_.ty, &p_.tz, &p_.ex, &p_.ey, &p_.ez,
        &p_.radius, &p_.mass, &p_.inv_mass, &p_.inv_inertia, &x0_,   &y0_,   &z0_})
    b += v->capacity() * sizeof(double);
  b += p_.id.capacity() * 4 + p_.type.capacity() * 2 + p_.color.capacity() * 4 + wall_held_.capacity() +
       ghost_.capacity();
  b += wall_shear_.capacity() * sizeof(ShearHistory) + wall_roll_.capacity() * sizeof(RollHistory) +
       nl_.bytes();
  return b;
}

}  // namespace grainflow::dem
