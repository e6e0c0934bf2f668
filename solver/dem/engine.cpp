#include "grainflow/solver/dem/engine.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <type_traits>

#include <omp.h>

#include "grainflow/solver/dem/hertz_mindlin.hpp"
#include "grainflow/solver/dem/integrator.hpp"
#include "grainflow/solver/dem/loop_hints.hpp"
#include "grainflow/solver/dem/pair_batch.hpp"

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

Engine::Engine(const EngineConfig& cfg, const MaterialSet& mats, ParticleStore particles)
    : cfg_(resolve_time_step(cfg, mats, particles)), mats_(mats), p_(std::move(particles)), gate_(cfg.gate) {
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
  grid_ = CellGrid(cfg_.tank, std::max(2.0 * rmax + cfg_.skin, 1e-12));
  check_domain();
  rebuild(cfg_.reorder_every > 0);
  if (rolling_) enable_rolling_history();
  compute_forces_setup_ = true;
  compute_forces();
  compute_forces_setup_ = false;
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
  return combine_history(wall_shear_[k], wall_roll_.empty() ? nullptr : &wall_roll_[k]);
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

void Engine::rebuild(bool reorder) {
  std::vector<std::uint32_t> order;
  if (reorder) {
    order = grid_.sorted_order(p_);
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
    ++stats_.reorders;
    builds_since_reorder_ = 0;
  }
  nl_.build(p_, cfg_.tank, grid_, cfg_.skin, threads(), order);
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
// grains, and that pass runs inside the force loop (compute_forces_impl, `drift_next`): a chunk of grains is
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
#pragma omp parallel num_threads(threads()) reduction(max : max_d2) reduction(| : lost)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    if (cfg_.tank.periodic_y)
      kick_drift_range<false, true, false>(n * t / nt, n * (t + 1) / nt, max_d2, lost);
    else
      kick_drift_range<false, false, false>(n * t / nt, n * (t + 1) / nt, max_d2, lost);
  }
  end_drift(max_d2, lost);
}

void Engine::end_drift(double max_d2, unsigned lost) {
  time_ += cfg_.dt;
  if (lost != 0U) check_domain();  // throws ParticleLostError naming the first lost grain
  max_displacement_sq_ = max_d2;
}

// The loop on raw pointers and selects (no branch): GCC vectorizes it. Through the store's vectors and with
// if/else, or a bool read inside the loop, it stayed scalar, reloading each array's pointer per grain.
template <bool kClosingKick, bool kPeriodic, bool kBodyForces>
void Engine::kick_drift_range(std::size_t i0, std::size_t i1, double& max_d2_out, unsigned& lost_out) {
  const double dt = cfg_.dt;
  const double half = 0.5 * dt;
  const TankConfig& t = cfg_.tank;
  const double w = t.width, height = t.height, length = t.length;
  const Vec3 g = cfg_.gravity;
  double* const __restrict x = p_.x.data();
  double* const __restrict y = p_.y.data();
  double* const __restrict z = p_.z.data();
  double* const __restrict vx = p_.vx.data();
  double* const __restrict vy = p_.vy.data();
  double* const __restrict vz = p_.vz.data();
  double* const __restrict wx = p_.wx.data();
  double* const __restrict wy = p_.wy.data();
  double* const __restrict wz = p_.wz.data();
  double* const __restrict fx = p_.fx.data();
  double* const __restrict fy = p_.fy.data();
  double* const __restrict fz = p_.fz.data();
  double* const __restrict tx = p_.tx.data();
  double* const __restrict ty = p_.ty.data();
  double* const __restrict tz = p_.tz.data();
  const double* const __restrict ex = p_.ex.data();
  const double* const __restrict ey = p_.ey.data();
  const double* const __restrict ez = p_.ez.data();
  const double* const __restrict mass = p_.mass.data();
  const double* const __restrict im = p_.inv_mass.data();
  const double* const __restrict ii = p_.inv_inertia.data();
  const double* const __restrict x0 = x0_.data();
  const double* const __restrict y0 = y0_.data();
  const double* const __restrict z0 = z0_.data();
  double max_d2 = 0.0;
  unsigned lost = 0;
  // Each grain's arithmetic is that of kick(), drift() (integrator.hpp) and the wrap, in the same order (the
  // closing kick is a second identical addition); then, with kBodyForces, the next evaluation's starting
  // values F = m g + external, T = 0 (as body_forces in compute_forces_impl).
#pragma omp simd reduction(max : max_d2) reduction(| : lost)
  for (std::size_t i = i0; i < i1; ++i) {
    const double a = half * im[i];
    const double b = half * ii[i];
    double ux = vx[i], uy = vy[i], uz = vz[i];
    double ox = wx[i], oy = wy[i], oz = wz[i];
    auto half_kick = [&] {
      ux += a * fx[i];
      uy += a * fy[i];
      uz += a * fz[i];
      ox += b * tx[i];
      oy += b * ty[i];
      oz += b * tz[i];
    };
    if constexpr (kClosingKick) half_kick();  // the previous step's
    half_kick();
    vx[i] = ux;
    vy[i] = uy;
    vz[i] = uz;
    wx[i] = ox;
    wy[i] = oy;
    wz[i] = oz;
    const double xn = x[i] + dt * ux;
    double yn = y[i] + dt * uy;
    const double zn = z[i] + dt * uz;
    if constexpr (kPeriodic) yn = yn < 0.0 ? yn + w : (yn >= w ? yn - w : yn);
    x[i] = xn;
    y[i] = yn;
    z[i] = zn;
    const double dx = xn - x0[i];
    const double dy = kPeriodic ? minimum_image(yn - y0[i], w) : yn - y0[i];
    const double dz = zn - z0[i];
    max_d2 = std::max(max_d2, dx * dx + dy * dy + dz * dz);
    // Negated tests so that NaN counts as lost.
    const bool inside =
        (zn >= 0.0) & (zn <= height) & (xn >= 0.0) & (xn <= length) & (kPeriodic | ((yn >= 0.0) & (yn <= w)));
    lost |= inside ? 0U : 1U;
    if constexpr (kBodyForces) {
      fx[i] = mass[i] * g.x + ex[i];
      fy[i] = mass[i] * g.y + ey[i];
      fz[i] = mass[i] * g.z + ez[i];
      tx[i] = 0.0;
      ty[i] = 0.0;
      tz[i] = 0.0;
    }
  }
  max_d2_out = std::max(max_d2_out, max_d2);
  lost_out |= lost;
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

void Engine::compute_forces() {
  double max_d2 = 0.0;
  unsigned lost = 0;
  compute_forces(false, max_d2, lost);
}

void Engine::compute_forces(bool drift_next, double& max_d2, unsigned& lost) {
  if (rolling_) {
    if (cfg_.tank.periodic_y)
      compute_forces_impl<true, true>(drift_next, max_d2, lost);
    else
      compute_forces_impl<true, false>(drift_next, max_d2, lost);
  } else {
    if (cfg_.tank.periodic_y)
      compute_forces_impl<false, true>(drift_next, max_d2, lost);
    else
      compute_forces_impl<false, false>(drift_next, max_d2, lost);
  }
}

template <bool kRolling, bool kPeriodic>
void Engine::compute_forces_impl(bool drift_next, double& max_d2, unsigned& lost) {
  const std::size_t n = p_.size();
  const double dt = cfg_.dt;
  const bool limit = cfg_.limit_normal_force;
  const bool update = !compute_forces_setup_;
  const Vec3 g = cfg_.gravity;
  const double period = cfg_.tank.width;
  const bool gate_on = gate_.present(time_);
  const Vec3 gate_v = gate_.velocity(time_);
  const double gate_x0 = cfg_.gate.face_x, gate_x1 = cfg_.gate.face_x + cfg_.gate.thickness;
  const std::size_t slots = wall_slots_;
  const std::size_t nplanes = planes_.size();
  const std::size_t ntypes = table_.types();
  const PlaneWall* planes = planes_.data();
  double max_ratio = stats_.max_overlap_ratio;

  const double* px = p_.x.data();
  const double* py = p_.y.data();
  const double* pz = p_.z.data();
  const double* pvx = p_.vx.data();
  const double* pvy = p_.vy.data();
  const double* pvz = p_.vz.data();
  const double* pwx = p_.wx.data();
  const double* pwy = p_.wy.data();
  const double* pwz = p_.wz.data();
  const double* rad = p_.radius.data();
  const double* mass = p_.mass.data();
  const std::uint16_t* type = p_.type.data();
  const GrainArrays grains{px, py, pz, pvx, pvy, pvz, pwx, pwy, pwz, rad, mass};
  const bool drag = p_.fluid_drag_enabled() && !compute_forces_setup_;
  double* ffx = p_.fx.data();
  double* ffy = p_.fy.data();
  double* ffz = p_.fz.data();
  double* ttx = p_.tx.data();
  double* tty = p_.ty.data();
  double* ttz = p_.tz.data();
  std::uint8_t* const wall_held = wall_held_.data();
  if (wall_near_.size() != n) wall_near_.assign(n, 0);
  std::uint8_t* const near = wall_near_.data();
  const int nt = threads();

  // Half list (neighbor_list.hpp): each pair once, in the row of its lower slot, the reaction written to the
  // partner. Chunk c of K rows writes only into chunks c and c + 1, so the even chunks run in parallel, then
  // the odd ones: no two threads write the same grain, no atomics. The cut depends on the list alone, and
  // within a chunk the rows run in order, so every grain's sums are the same additions in the same order for
  // any thread count and any schedule.
  // Body forces first: F_i = m_i g + external, T_i = 0; the pairs and walls are added to them. Even chunk c
  // sets them for its rows and those of chunk c + 1 before it writes there: in the even pass nothing else
  // touches either chunk, and the odd pass comes after (one parallel region and one pass over the forces
  // fewer than a loop of its own). Within run() the previous step's fused drift has set them already.
  const bool body_set = body_forces_set_;
  auto body_forces = [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      ffx[i] = mass[i] * g.x + p_.ex[i];
      ffy[i] = mass[i] * g.y + p_.ey[i];
      ffz[i] = mass[i] * g.z + p_.ez[i];
      ttx[i] = 0.0;
      tty[i] = 0.0;
      ttz[i] = 0.0;
    }
  };
  const std::size_t chunk = nl_.chunk_rows();
  const std::size_t nchunks = n == 0 ? 0 : (n + chunk - 1) / chunk;
  if (batches_.size() < static_cast<std::size_t>(nt)) batches_.resize(static_cast<std::size_t>(nt));
  // Partners lie up to K = chunk_rows() slots from their row. A grain's arrays are first touched when it is
  // the farthest partner of a row about K rows earlier (the next x slice of cells), and that stream runs
  // ahead of the rows through some 17 arrays. Where the window is wide (K >= kPrefetchWindow rows: slabs a
  // few times the reference width, 100k-1M grains), each row prefetches those arrays just past its farthest
  // partner: one prefetch per array and row, and the next rows' far partners then hit in cache (docs/dem.md,
  // "Session 11": 1M grains 1.10-1.13x, 100k 1.13-1.16x). In a narrow slab (10k grains and the reference, K ~
  // 515 and 553) the whole window stays in cache and the prefetches only cost issue slots (10k: 0.95x), so
  // they are off.
  constexpr std::uint32_t kPrefetchWindow = 1024;
  constexpr std::uint32_t kPrefetchAhead = 16;  // slots past the farthest partner (two lines of doubles)
  const bool prefetch_partners = nl_.chunk_rows() >= kPrefetchWindow;
  const std::uint32_t* const off = nl_.offsets_data();
  const std::uint32_t* const nbr = nl_.neighbors_data();
  std::uint8_t* const tch = nl_.touching_data();
  ShearHistory* const shr = nl_.shear_data();
  RollHistory* const rol = kRolling ? nl_.roll_data() : nullptr;
  // schedule(static): thread t takes the t-th contiguous run of chunks in both passes, the same run each
  // step, so a chunk's list, histories and forces stay in the cache of the core that works on them (against
  // `dynamic, 1`: 1.18x on 2 threads with the default OpenMP wait policy, no change with a passive one).
  // Which thread runs a chunk never changes a result.
  for (std::size_t parity = 0; parity < 2; ++parity) {
#pragma omp parallel for schedule(static) num_threads(nt) reduction(max                              \
                                                                    : max_ratio, max_d2) reduction(| \
                                                                                                   : lost)
    for (std::size_t c = parity; c < nchunks; c += 2) {
      PairBatch& b = batches_[static_cast<std::size_t>(omp_get_thread_num())];
      const std::size_t row_end = std::min(n, (c + 1) * chunk);
      const std::size_t last_slot = n - 1;  // a local copy: the prefetch below would reload the shared n
      if (parity == 0 && !body_set) body_forces(c * chunk, std::min(n, (c + 2) * chunk));
      // The chunk's grains that touch a plane or may touch the gate, or hold a wall history: one SIMD loop
      // per plane, with the distance the wall law computes (the same value, so the same test); the blocks
      // below run the law for these grains only (a few per cent of them).
      {
        const std::size_t r0 = c * chunk;
        GRAINFLOW_IVDEP
        for (std::size_t i = r0; i < row_end; ++i) {
          const bool gate_near = (px[i] + rad[i] > gate_x0) & (px[i] - rad[i] < gate_x1);
          near[i] = static_cast<std::uint8_t>(wall_held[i] | ((gate_on & gate_near) ? 1U : 0U));
        }
        for (std::size_t s = 0; s < nplanes; ++s) {
          const Vec3 point = planes[s].point, normal = planes[s].normal;
          GRAINFLOW_IVDEP
          for (std::size_t i = r0; i < row_end; ++i) {
            const double dist = dot(Vec3{px[i], py[i], pz[i]} - point, normal);
            near[i] = static_cast<std::uint8_t>(near[i] | (dist < rad[i] ? 1U : 0U));
          }
        }
      }
      // Blocks of rows whose list entries fit the batch (pair_batch.hpp: gather, evaluate, scatter).
      for (std::size_t i0 = c * chunk, i1 = i0; i0 < row_end; i0 = i1) {
        b.clear();
        std::uint32_t* bk = b.entry();
        std::uint32_t* bj = b.partner();
        std::uint32_t* bi = b.row();
        // Pass 1a: the distance test on every entry, touching pairs appended without a branch.
        std::size_t m = 0;
        std::size_t nbroken = 0;
        std::size_t block_entries = 0;
        std::uint32_t* broken = b.broken();
        for (; i1 < row_end; ++i1) {
          const std::size_t len = off[i1 + 1] - off[i1];
          // The block is cut by list entries (not pairs): the branch-free appends write one slot per entry.
          if (block_entries + len > b.capacity() || i1 - i0 >= b.capacity()) {
            if (i1 > i0) break;
            b.reserve(2 * len);  // an empty block: a row longer than the batch grows it
            bk = b.entry();
            bj = b.partner();
            bi = b.row();
            broken = b.broken();
          }
          block_entries += len;
          const double xi = px[i1], yi = py[i1], zi = pz[i1], ri = rad[i1];
          std::uint32_t farthest = static_cast<std::uint32_t>(i1);  // the row's farthest partner slot
          for (std::uint32_t k = off[i1], ke = off[i1 + 1]; k < ke; ++k) {
            const std::uint32_t j = nbr[k];
            // |x_i - x_j|^2 (minimum image in a periodic slab): the operations of gather_pair_fields().
            const double dx = xi - px[j];
            const double dy = kPeriodic ? minimum_image(yi - py[j], period) : yi - py[j];
            const double dz = zi - pz[j];
            const double rsq = dx * dx + dy * dy + dz * dz;
            const double radsum = ri + rad[j];
            const bool touch = rsq < radsum * radsum;
            // LIGGGHTS surfacesClose: the history is reset when the pair comes apart. The entries that came
            // apart are listed without a branch and cleared after the loop: a branch on `touch` would be
            // mispredicted for a good share of the entries.
            const unsigned now = touch ? 1U : 0U;
            broken[nbroken] = k;
            nbroken += tch[k] & (now ^ 1U);
            tch[k] = static_cast<std::uint8_t>(now);
            // The history array streams through memory (24 B per entry): ask for it now, pass 1b reads it.
            __builtin_prefetch(shr + k);
            farthest = std::max(farthest, j);
            // Only the indices: pass 1b recomputes the separation of the touching pairs (the same operations,
            // so the same values) from arrays still in L1. Fewer live pointers here: no spills.
            bk[m] = k;
            bj[m] = j;
            bi[m] = static_cast<std::uint32_t>(i1);
            m += now;
          }
          if (prefetch_partners) {  // the same for the whole loop: predicted
            const std::size_t ahead = std::min<std::size_t>(farthest + kPrefetchAhead, last_slot);
            for (const double* a : {px, py, pz, rad, pvx, pvy, pvz, pwx, pwy, pwz, mass})
              __builtin_prefetch(a + ahead);
            for (const double* a : {ffx, ffy, ffz, ttx, tty, ttz}) __builtin_prefetch(a + ahead, 1);
          }
        }
        b.set_size(m);
        for (std::size_t q = 0; q < nbroken; ++q) nl_.clear_history(broken[q]);
        // Pass 1b: the rest of each touching pair's inputs (pair_batch.cpp).
        if (ntypes == 1) {
          b.fill_uniform_constants(table_.grain(0, 0));
        } else {
          const std::uint32_t* const brow = b.row();
          double* const bkn = b.field(PairBatch::kKn);
          double* const bkt = b.field(PairBatch::kKt);
          double* const bgn = b.field(PairBatch::kGn);
          double* const bgt = b.field(PairBatch::kGt);
          double* const bmu = b.field(PairBatch::kMu);
          double* const bmur = b.field(PairBatch::kMuRoll);
          for (std::size_t m = 0, me = b.size(); m < me; ++m) {
            const PairConstants& pc = table_.grain(type[brow[m]], type[bj[m]]);
            bkn[m] = pc.kn_coef;
            bkt[m] = pc.kt_coef;
            bgn[m] = pc.gn_coef;
            bgt[m] = pc.gt_coef;
            bmu[m] = pc.friction;
            bmur[m] = pc.rolling_friction;
          }
        }
        gather_pair_fields<kPeriodic>(b, grains, period, shr, rol);
        // Pass 2: the law on the whole block.
        evaluate_pair_batch(b, dt, kRolling, limit, update);
        // Pass 3: the histories back, the reactions, the rows' own sums (flat loops over the pairs: the
        // additions of a row-by-row loop in its order), then the walls.
        const double* const bfx = b.field(PairBatch::kFx);
        const double* const bfy = b.field(PairBatch::kFy);
        const double* const bfz = b.field(PairBatch::kFz);
        const double* const btx = b.field(PairBatch::kTx);
        const double* const bty = b.field(PairBatch::kTy);
        const double* const btz = b.field(PairBatch::kTz);
        const double* const bex = b.field(PairBatch::kEx);
        const double* const bey = b.field(PairBatch::kEy);
        const double* const bez = b.field(PairBatch::kEz);
        const double* const bcrj = b.field(PairBatch::kCrj);
        const double* const bratio = b.field(PairBatch::kRatio);
        const double* const bs0 = b.field(PairBatch::kS0);
        const double* const bs1 = b.field(PairBatch::kS1);
        const double* const bs2 = b.field(PairBatch::kS2);
        const double* const bm0 = b.field(PairBatch::kM0);
        const double* const bm1 = b.field(PairBatch::kM1);
        const double* const bm2 = b.field(PairBatch::kM2);
        // The histories back (each entry once: any order) and the largest overlap (max: exact in any order).
        for (std::size_t m = 0, me = b.size(); m < me; ++m) {
          ShearHistory& h = shr[bk[m]];
          h.shear[0] = bs0[m];
          h.shear[1] = bs1[m];
          h.shear[2] = bs2[m];
          max_ratio = std::max(max_ratio, bratio[m]);
        }
        if constexpr (kRolling) {
          for (std::size_t m = 0, me = b.size(); m < me; ++m) {
            RollHistory& hr = rol[bk[m]];
            hr.roll[0] = bm0[m];
            hr.roll[1] = bm1[m];
            hr.roll[2] = bm2[m];
          }
        }
        // The partners, flat over the block's pairs in list order: -F, and the torque -crj (en x Ft) + M_r
        // (seen from j, en and Ft change sign). A partner j lies in a later row than its pair's row, so all
        // of a grain's partner terms are in before its own row is finished below, in the order of a
        // row-by-row loop: the same sums.
        const std::size_t np = b.size();
        for (std::size_t m = 0; m < np; ++m) {
          const std::uint32_t j = bj[m];
          ffx[j] -= bfx[m];
          ffy[j] -= bfy[m];
          ffz[j] -= bfz[m];
          const double crj = bcrj[m];
          if constexpr (kRolling) {
            ttx[j] += -crj * bex[m] + bm0[m];
            tty[j] += -crj * bey[m] + bm1[m];
            ttz[j] += -crj * bez[m] + bm2[m];
          } else {
            ttx[j] -= crj * bex[m];
            tty[j] -= crj * bey[m];
            ttz[j] -= crj * bez[m];
          }
        }
        // Each row's own pairs summed from zero in list order (flat: no per-row loop whose trip count of 0
        // to ~6 is mispredicted at every row), then added to what the grain holds, as the row loop did.
        const std::size_t nrows = i1 - i0;
        {
          double* const rfx = b.row_sum(0);
          double* const rfy = b.row_sum(1);
          double* const rfz = b.row_sum(2);
          double* const rtx = b.row_sum(3);
          double* const rty = b.row_sum(4);
          double* const rtz = b.row_sum(5);
          for (std::size_t c = 0; c < 6; ++c) std::fill_n(b.row_sum(c), nrows, 0.0);
          for (std::size_t m = 0; m < np; ++m) {
            const std::size_t r = bi[m] - i0;
            rfx[r] += bfx[m];
            rfy[r] += bfy[m];
            rfz[r] += bfz[m];
            rtx[r] += btx[m];
            rty[r] += bty[m];
            rtz[r] += btz[m];
          }
          for (std::size_t r = 0; r < nrows; ++r) {
            const std::size_t i = i0 + r;
            ffx[i] += rfx[r];
            ffy[i] += rfy[r];
            ffz[i] += rfz[r];
            ttx[i] += rtx[r];
            tty[i] += rty[r];
            ttz[i] += rtz[r];
          }
        }
        // Walls, gate and drag, after the pairs as before; only the grains marked near above take the law.
        for (std::size_t i = i0; i < i1; ++i) {
          if (near[i] == 0U && !drag) continue;
          const Vec3 xi{px[i], py[i], pz[i]};
          const double ri = rad[i];
          const double mi = mass[i];
          const Vec3 vi{pvx[i], pvy[i], pvz[i]};
          const Vec3 wi{pwx[i], pwy[i], pwz[i]};
          const std::size_t ti = type[i];
          Vec3 f{ffx[i], ffy[i], ffz[i]};
          Vec3 tq{ttx[i], tty[i], ttz[i]};
          // Walls and gate: same law, R* = r_i, m* = m_i. LIGGGHTS surface model for walls:
          // wr = cr w_i / r_c (r_c = centre-to-wall distance), vtr = vt + en x (cr w_i).
          const PairConstants& wpc = table_.wall(ti);
          ShearHistory* wh = &wall_shear_[i * slots];
          RollHistory* whr = wall_roll_.empty() ? nullptr : &wall_roll_[i * slots];  // non-null when kRolling
          // Clear a slot's history where it may be non-zero (wall_held_: elsewhere it is zero already).
          unsigned held = wall_held[i];
          auto clear_wall = [&](std::size_t s) {
            const unsigned bit = 1U << s;
            if (held & bit) {
              wh[s].clear();
              if (whr) whr[s].clear();
              held &= ~bit;
            }
          };
          auto wall_contact = [&](Vec3 en, double dist, Vec3 vwall, std::size_t s) {
            ContactGeometry geo;
            geo.en = en;
            geo.deltan = ri - dist;
            geo.reff = ri;
            geo.meff = mi;
            geo.cri = ri - 0.5 * geo.deltan;
            geo.vr = vi - vwall;
            geo.w_lever = geo.cri * wi;
            geo.w_roll = (dist > 0.0 ? geo.cri / dist : 1.0) * wi;
            const ContactForce cf =
                hertz_history<kRolling>(wpc, geo, dt, limit, update, wh[s], kRolling ? &whr[s] : nullptr);
            f += cf.force;
            tq += cf.torque;
            max_ratio = std::max(max_ratio, 0.5 * geo.deltan / ri);
            held |= 1U << s;
          };
          for (std::size_t s = 0; s < nplanes; ++s) {
            const double dist = dot(xi - planes[s].point, planes[s].normal);
            if (dist < ri)
              wall_contact(planes[s].normal, dist, Vec3{}, s);
            else
              clear_wall(s);
          }
          bool touching_gate = false;
          if (gate_on && xi.x + ri > gate_x0 && xi.x - ri < gate_x1) {
            if (const auto c = gate_.contact(xi, ri, time_)) {
              wall_contact(c->normal, c->distance, gate_v, nplanes);
              touching_gate = true;
            }
          }
          if (!touching_gate) clear_wall(nplanes);
          if (drag) {
            // Fluid drag with the held coefficient and fluid velocity, at this step's (half-step) velocity:
            // F = beta (u_f - v_i) (Di Felice 1994 linearised per CFD step;
            // solver/coupling/fluid_forces.cpp).
            const double beta = p_.drag_beta[i];
            const Vec3 fd{beta * (p_.fluid_ux[i] - vi.x), beta * (p_.fluid_uy[i] - vi.y),
                          beta * (p_.fluid_uz[i] - vi.z)};
            f += fd;
            p_.drag_impulse_x[i] += fd.x * dt;
            p_.drag_impulse_y[i] += fd.y * dt;
            p_.drag_impulse_z[i] += fd.z * dt;
          }
          wall_held[i] = static_cast<std::uint8_t>(held);
          ffx[i] = f.x;
          ffy[i] = f.y;
          ffz[i] = f.z;
          ttx[i] = tq.x;
          tty[i] = tq.y;
          ttz[i] = tq.z;
        }
      }
      // The next step's kick and drift (run()): after odd chunk c, chunks c and c + 1 are complete (no later
      // chunk writes into them) and no other chunk of this pass reads them. Chunk 0 is complete after the
      // even pass; chunk 1 takes it.
      if (drift_next && parity == 1)
        kick_drift_range<true, kPeriodic, true>(c == 1 ? 0 : c * chunk, std::min(n, (c + 2) * chunk), max_d2,
                                                lost);
    }
  }
  if (drift_next && nchunks == 1) kick_drift_range<true, kPeriodic, true>(0, n, max_d2, lost);
  body_forces_set_ = drift_next;
  stats_.max_overlap_ratio = max_ratio;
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
  b += p_.id.capacity() * 4 + p_.type.capacity() * 2 + p_.color.capacity() * 4 + wall_held_.capacity();
  b += wall_shear_.capacity() * sizeof(ShearHistory) + wall_roll_.capacity() * sizeof(RollHistory) +
       nl_.bytes();
  return b;
}

}  // namespace grainflow::dem
