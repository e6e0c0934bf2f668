#include "grainflow/solver/dem/packing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <numbers>
#include <random>
#include <stdexcept>
#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/dem/quench.hpp"

namespace grainflow::dem {

EngineConfig packing_engine_config(const PackingConfig& cfg) {
  EngineConfig e;
  e.dt = cfg.dt;
  e.skin = cfg.skin;
  e.threads = cfg.threads;
  e.tank.length = cfg.column_length + cfg.gate_thickness + 10.0 * cfg.diameter;
  e.tank.width = cfg.width;
  // Lattice sites a = spacing d_max apart hold grains of mean volume (pi/6) d^3 (1 + s^2) (below).
  const double s = cfg.size_spread;
  const double lattice_phi =
      std::numbers::pi / 6.0 * (1.0 + s * s) / std::pow(cfg.lattice_spacing * (1.0 + s), 3);
  e.tank.height = cfg.column_height * (cfg.phi_target / lattice_phi) * 1.1 + 20.0 * cfg.diameter;
  e.tank.periodic_y = !cfg.side_walls;
  e.gate = GateConfig{GateMode::closed, cfg.column_length, cfg.gate_thickness, 1.0, 0.0};
  return e;
}

MaterialSet packing_materials(const PackingConfig& cfg, bool filling) {
  Interaction gg = cfg.grain_grain, gw = cfg.grain_wall;
  if (filling) {
    gg = Interaction{cfg.fill_restitution, cfg.fill_friction, cfg.fill_rolling_friction};
    gw = Interaction{cfg.fill_restitution, cfg.fill_friction, cfg.fill_rolling_friction};
  }
  MaterialSet m = MaterialSet::single(cfg.grain, gg, cfg.wall, gw);
  m.normal_model = cfg.normal_model;
  m.characteristic_velocity = cfg.characteristic_velocity;
  return m;
}

namespace {

// Volume fraction of a sphere (centre c, radius r) lying in a < s < b along one axis.
double slab_fraction(double c, double r, double a, double b) {
  auto below = [r](double t) {  // fraction of the sphere below the plane at signed offset t from the centre
    if (t <= -r) return 0.0;
    if (t >= r) return 1.0;
    const double h = r + t;  // cap height: V = pi h^2 (3r - h) / 3
    return h * h * (3.0 * r - h) / (4.0 * r * r * r);
  };
  return std::max(0.0, below(b - c) - below(a - c));
}

}  // namespace

double solid_fraction(const ParticleStore& p, double x0, double x1, double z0, double z1, double width) {
  double v = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    if (p.x[i] + r <= x0 || p.x[i] - r >= x1 || p.z[i] + r <= z0 || p.z[i] - r >= z1) continue;
    v += 4.0 / 3.0 * std::numbers::pi * r * r * r * slab_fraction(p.x[i], r, x0, x1) *
         slab_fraction(p.z[i], r, z0, z1);
  }
  return v / ((x1 - x0) * (z1 - z0) * width);
}

double solid_fraction(const ParticleStore& p, double x0, double x1, double y0, double y1, double z0,
                      double z1) {
  double v = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    if (p.x[i] + r <= x0 || p.x[i] - r >= x1 || p.y[i] + r <= y0 || p.y[i] - r >= y1 || p.z[i] + r <= z0 ||
        p.z[i] - r >= z1)
      continue;
    v += 4.0 / 3.0 * std::numbers::pi * r * r * r * slab_fraction(p.x[i], r, x0, x1) *
         slab_fraction(p.y[i], r, y0, y1) * slab_fraction(p.z[i], r, z0, z1);
  }
  return v / ((x1 - x0) * (y1 - y0) * (z1 - z0));
}

double surface_height(const ParticleStore& p, double x0, double x1, double bin) {
  const int nb = std::max(1, static_cast<int>(std::floor((x1 - x0) / bin)));
  std::vector<double> top(static_cast<std::size_t>(nb), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int b = static_cast<int>(std::floor((p.x[i] - x0) / (x1 - x0) * nb));
    if (b < 0 || b >= nb) continue;
    top[static_cast<std::size_t>(b)] = std::max(top[static_cast<std::size_t>(b)], p.z[i] + p.radius[i]);
  }
  double s = 0.0;
  for (double t : top) s += t;
  return s / nb;
}

namespace {

class OneProcessPackingDem final : public PackingDem {
 public:
  OneProcessPackingDem(const PackingConfig& cfg, ParticleStore lattice)
      : cfg_(cfg),
        engine_(std::make_unique<Engine>(packing_engine_config(cfg), packing_materials(cfg, true),
                                         std::move(lattice))) {}
  void run(std::uint64_t steps) override { engine_->run(steps); }
  double time() const override { return engine_->time(); }
  double kinetic_energy() override { return engine_->kinetic_energy(); }
  double max_speed() override { return engine_->max_speed(); }
  std::uint64_t grains_faster_than(double speed) override { return engine_->grains_faster_than(speed); }
  double total_mass() const override {
    double m = 0.0;
    for (double mass : engine_->particles().mass) m += mass;
    return m;
  }
  void set_materials(bool filling) override { engine_->set_materials(packing_materials(cfg_, filling)); }
  void stop_grains() override {
    ParticleStore& q = engine_->particles();
    for (auto* v : {&q.vx, &q.vy, &q.vz, &q.wx, &q.wy, &q.wz}) std::fill(v->begin(), v->end(), 0.0);
  }
  void quench_grains() override { stop_grains_moving_against_their_force(engine_->particles()); }
  ParticleStore grains() override { return engine_->particles(); }
  EngineState state() override { return engine_->capture_state(); }
  void resume(const EngineState& state, bool filling) override {
    engine_ = std::make_unique<Engine>(packing_engine_config(cfg_), packing_materials(cfg_, filling), state);
  }

 private:
  const PackingConfig& cfg_;
  std::unique_ptr<Engine> engine_;
};

}  // namespace

std::unique_ptr<PackingDem> one_process_packing_dem(const PackingConfig& cfg, ParticleStore lattice) {
  return std::make_unique<OneProcessPackingDem>(cfg, std::move(lattice));
}

PackingResult pack_column(PackingConfig cfg) {
  const double d = cfg.diameter, r = 0.5 * d;
  if (!(cfg.lattice_spacing > 1.0 + 2.0 * cfg.jitter))
    throw std::invalid_argument("packing: lattice_spacing must exceed 1 + 2 jitter (no initial overlap)");
  if (!(cfg.phi_target > 0.0 && cfg.phi_target < 0.74))
    throw std::invalid_argument("packing: phi_target must be in (0, 0.74)");
  if (!(cfg.fast_grain_share >= 0.0 && cfg.fast_grain_share <= 1e-2))
    throw std::invalid_argument("packing: fast_grain_share must be in [0, 0.01]");
  if (cfg.check_every == 0 || cfg.quench_every == 0 || cfg.check_every % cfg.quench_every != 0)
    throw std::invalid_argument("packing: check_every must be a positive multiple of quench_every (> 0)");
  const double spread = cfg.size_spread;
  if (!(spread >= 0.0 && spread <= 0.5))
    throw std::invalid_argument("packing: size_spread must be in [0, 0.5]");
  // Diameters uniform in d (1 + s u), u uniform in [-1, 1): the mean grain volume is
  // (pi/6) d^3 E[(1 + s u)^3] = (pi/6) d^3 (1 + s^2) (the odd moments of u vanish, E[u^2] = 1/3).
  const double vgrain = std::numbers::pi / 6.0 * d * d * d * (1.0 + spread * spread);
  const auto n = static_cast<std::size_t>(
      std::llround(cfg.phi_target * cfg.column_length * cfg.width * cfg.column_height / vgrain));
  const double a = cfg.lattice_spacing * d * (1.0 + spread);  // sites far enough apart for the largest grain
  const int nx = static_cast<int>(std::floor(cfg.column_length / a));
  const int ny = static_cast<int>(std::floor(cfg.width / a));
  if (nx < 1 || ny < 1) throw std::invalid_argument("packing: column narrower than one grain");
  const double ax = cfg.column_length / nx, ay = cfg.width / ny;  // >= a
  const std::size_t per_layer = static_cast<std::size_t>(nx) * ny;
  const std::size_t layers = (n + per_layer - 1) / per_layer;

  std::mt19937_64 rng(cfg.seed);
  // uniform in [-1, 1) from raw 53-bit draws: identical on every standard library
  auto uniform = [&rng]() { return static_cast<double>(rng() >> 11) * 0x1.0p-52 - 1.0; };
  ParticleStore p;
  std::uint32_t id = 0;
  for (std::size_t k = 0; k < layers && id < n; ++k) {
    std::vector<std::size_t> sites(per_layer);
    for (std::size_t s = 0; s < per_layer; ++s) sites[s] = s;
    if ((k + 1) * per_layer > n) {  // last, partial layer: random sites (Fisher-Yates with raw draws)
      for (std::size_t s = per_layer - 1; s > 0; --s) std::swap(sites[s], sites[rng() % (s + 1)]);
    }
    for (std::size_t s = 0; s < per_layer && id < n; ++s) {
      const int i = static_cast<int>(sites[s] % static_cast<std::size_t>(nx));
      const int j = static_cast<int>(sites[s] / static_cast<std::size_t>(nx));
      const double x = ax * (i + 0.5) + cfg.jitter * d * uniform();
      const double y = ay * (j + 0.5) + cfg.jitter * d * uniform();
      const double z = 0.5 * a + a * static_cast<double>(k) + cfg.jitter * d * uniform();
      const int strip =
          std::clamp(static_cast<int>(std::floor(x / cfg.column_length * cfg.strips)), 0, cfg.strips - 1);
      // Equal grains draw no radius, so that their packings do not depend on the spread code path.
      const double ri = spread > 0.0 ? r * (1.0 + spread * uniform()) : r;
      p.add(id++, {x, y, std::max(z, ri * 1.001)}, ri, cfg.grain.density, 0, strip);
    }
  }

  const std::size_t placed = p.size();
  const std::unique_ptr<PackingDem> dem =
      cfg.make_dem ? cfg.make_dem(cfg, std::move(p)) : one_process_packing_dem(cfg, std::move(p));
  PackingDem& eng = *dem;
  const double g = physical_constants::gravity;
  const double ke_scale = eng.total_mass() * g * d;  // N m g d with m the mean grain mass
  PackingResult res;
  using Stage = PackingCheckpoint::Stage;
  using Moment = PackingConfig::CheckpointMoment;
  Stage stage = Stage::fill;
  std::uint64_t total_steps = 0, stage_start = 0, first_restore_steps = 0;
  bool fill_ok = false;
  if (cfg.resume_from) {
    const PackingCheckpoint& c = *cfg.resume_from;
    if (c.grains != placed)
      throw std::invalid_argument("packing: the checkpoint holds " + std::to_string(c.grains) +
                                  " grains, this column's lattice " + std::to_string(placed));
    eng.resume(c.state, c.stage == Stage::fill);
    stage = c.stage;
    total_steps = c.total_steps;
    stage_start = c.stage_steps;
    res.fill_steps = c.fill_steps;
    fill_ok = c.fill_settled;
    first_restore_steps = c.first_restore_steps;
    res.velocities_reset = stage == Stage::restore_after_stop;
    res.quenched = stage == Stage::quench || stage == Stage::restore_after_quench;
    res.resumed_at_step = c.total_steps;
    cfg.resume_from.reset();  // the DEM holds the state now
  }
  auto save_checkpoint = [&](std::uint64_t stage_steps) {
    PackingCheckpoint c;
    c.stage = stage;
    c.grains = placed;
    c.stage_steps = stage_steps;
    c.total_steps = total_steps;
    c.fill_steps = res.fill_steps;
    c.fill_settled = fill_ok;
    c.first_restore_steps = first_restore_steps;
    c.state = eng.state();
    cfg.save_checkpoint(c);
    ++res.checkpoints_written;
  };
  const bool checkpoints = cfg.checkpoint_due && cfg.save_checkpoint;
  // Grains allowed at the speed threshold or above when the restore ends (0 below 1 / fast_grain_share).
  const auto fast_allowed =
      static_cast<std::uint64_t>(std::floor(cfg.fast_grain_share * static_cast<double>(placed)));
  PackingProgress progress;
  // One stage from `done` steps on: until settled (and min_steps done), max_steps, or a cancel. The quench
  // never settles: it runs its max_steps.
  auto settle = [&](std::uint64_t done, std::uint64_t max_steps, std::uint64_t min_steps) {
    const bool check_speed = stage != Stage::fill, quench = stage == Stage::quench;
    while (done < max_steps) {
      if (quench) {
        for (std::uint64_t k = 0; k < cfg.check_every; k += cfg.quench_every) {
          eng.run(cfg.quench_every);
          eng.quench_grains();
        }
      } else {
        eng.run(cfg.check_every);
      }
      done += cfg.check_every;
      total_steps += cfg.check_every;
      const double ke = eng.kinetic_energy() / ke_scale;
      const std::uint64_t fast = check_speed ? eng.grains_faster_than(cfg.speed_tolerance) : 0;
      const bool settled =
          !quench && done >= min_steps && ke < cfg.ke_tolerance && (!check_speed || fast <= fast_allowed);
      progress.stage = quench        ? PackingProgress::Stage::quench
                       : check_speed ? PackingProgress::Stage::restore
                                     : PackingProgress::Stage::fill;
      progress.grains = placed;
      progress.steps = total_steps;
      progress.stage_steps = done;
      progress.stage_min_steps = min_steps;
      progress.stage_max_steps = max_steps;
      progress.kinetic_ratio = ke;
      progress.kinetic_tolerance = cfg.ke_tolerance;
      progress.fast_grains = fast;
      progress.fast_grains_allowed = fast_allowed;
      progress.sim_time = eng.time();
      progress.check_steps = cfg.check_every;
      progress.quench_steps = cfg.quench_steps;
      if (cfg.should_stop && cfg.should_stop(progress)) {
        res.cancelled = true;
        // A checkpoint resumes with the next check's steps, so none where this check ended the stage.
        if (checkpoints && !settled && done < max_steps && cfg.checkpoint_due(progress, Moment::cancel))
          save_checkpoint(done);
        break;
      }
      if (cfg.verbose)
        std::fprintf(stderr, "  packing: t = %.4f s, step %llu, KE/(N m g d) = %.3e\n", eng.time(),
                     static_cast<unsigned long long>(done), ke);
      if (settled) return std::pair{done, true};
      if (checkpoints && done < max_steps && cfg.checkpoint_due(progress, Moment::check))
        save_checkpoint(done);
    }
    return std::pair{done, false};
  };
  auto stage_ends = [&](Stage next) {
    stage = next;
    if (checkpoints && cfg.checkpoint_due(progress, Moment::stage_end)) save_checkpoint(0);
  };
  auto cancelled_result = [&] {
    res.particles = eng.grains();
    return res;
  };
  if (stage == Stage::fill) {
    // Filling: at least the free-fall time from the lattice top to the expected surface.
    const double lattice_top = 0.5 * a + a * static_cast<double>(layers);
    const double drop = std::max(lattice_top - cfg.column_height, d);
    const auto min_fill = static_cast<std::uint64_t>(std::sqrt(2.0 * drop / g) / cfg.dt);
    const auto [fill_steps, ok] = settle(stage_start, cfg.max_fill_steps, min_fill);
    if (res.cancelled) return cancelled_result();
    res.fill_steps = fill_steps;
    fill_ok = ok;
    eng.set_materials(false);  // restore mu and e
    stage_start = 0;
    stage_ends(Stage::restore);
  }
  bool restore_ok = false;
  const bool large = placed >= cfg.quench_min_grains;
  if (stage == Stage::restore) {
    // The first settle: a large column up to quench_after steps, a smaller one up to restore_steps.
    const auto [steps, ok] =
        settle(stage_start, large ? std::min(cfg.quench_after, cfg.restore_steps) : cfg.restore_steps,
               cfg.check_every);
    if (res.cancelled) return cancelled_result();
    first_restore_steps = steps;
    restore_ok = ok;
    if (!ok && large) {
      stage_start = 0;
      stage_ends(Stage::quench);
    } else if (!ok && eng.kinetic_energy() / ke_scale < cfg.ke_tolerance) {
      // Settled but for a few grains still rolling (PackingConfig::quench_min_grains): every grain stopped
      // once, and settled again; the rest check below then shows whether the column stays at rest by itself.
      eng.stop_grains();
      res.velocities_reset = true;
      stage_start = 0;
      stage_ends(Stage::restore_after_stop);
    }
  }
  if (stage == Stage::quench) {
    // A column that does not settle by itself (a ringing bed, a rolling sphere): quenched (PackingConfig).
    res.quenched = true;
    settle(stage_start, cfg.quench_steps, cfg.quench_steps);
    if (res.cancelled) return cancelled_result();
    stage_start = 0;
    stage_ends(Stage::restore_after_quench);
  }
  std::uint64_t restore_steps = first_restore_steps;
  if (stage == Stage::restore_after_stop || stage == Stage::restore_after_quench) {
    const auto [more_steps, ok] = settle(stage_start, cfg.restore_steps, cfg.check_every);
    if (res.cancelled) return cancelled_result();
    restore_steps += more_steps;
    restore_ok = ok;
  }
  if (res.quenched) res.quench_steps = cfg.quench_steps;
  res.restore_steps = restore_steps;
  res.settled = fill_ok && restore_ok;
  res.final_kinetic_ratio = eng.kinetic_energy() / ke_scale;
  res.max_speed = eng.max_speed();
  res.fast_grains = eng.grains_faster_than(cfg.speed_tolerance);
  // The settled column behind the closed gate, run on with its contact histories: it must stay at rest.
  eng.run(cfg.rest_check_steps);
  res.rest_max_speed = eng.max_speed();

  res.particles = eng.grains();
  const ParticleStore& q = res.particles;
  res.surface_height = surface_height(q, 0.0, cfg.column_length, 2.0 * d);
  const double x0 = 3.0 * d, x1 = cfg.column_length - 3.0 * d;
  const double z0 = 3.0 * d, z1 = res.surface_height - 3.0 * d;
  // Between side walls the layers next to them are looser (wall ordering): leave 3 d out where the slab
  // is wide enough to keep an interior; a periodic slab has no walls in y.
  const bool cut_y = cfg.side_walls && cfg.width >= 12.0 * d;
  const double y0 = cut_y ? 3.0 * d : 0.0, y1 = cut_y ? cfg.width - 3.0 * d : cfg.width;
  auto phi_of = [&](double za, double zb) {
    return cut_y ? solid_fraction(q, x0, x1, y0, y1, za, zb) : solid_fraction(q, x0, x1, za, zb, cfg.width);
  };
  res.phi = z1 > z0 && x1 > x0 ? phi_of(z0, z1) : 0.0;
  for (double z = 0.0; z + d <= res.surface_height; z += d)
    res.profile.push_back({z + 0.5 * d, phi_of(z, z + d)});
  // Spread: the interior cut into nbx x nbz boxes of about 4 d by 4 d (at least two each way).
  if (z1 > z0 && x1 > x0) {
    const int nbx = std::max(2, static_cast<int>(std::floor((x1 - x0) / (4.0 * d))));
    const int nbz = std::max(2, static_cast<int>(std::floor((z1 - z0) / (4.0 * d))));
    const double bx = (x1 - x0) / nbx, bz = (z1 - z0) / nbz;
    double sum = 0.0, sum2 = 0.0;
    res.phi_min = 1.0;
    res.phi_max = 0.0;
    for (int i = 0; i < nbx; ++i)
      for (int k = 0; k < nbz; ++k) {
        const double xa = x0 + bx * i, za = z0 + bz * k;
        const double f = cut_y ? solid_fraction(q, xa, xa + bx, y0, y1, za, za + bz)
                               : solid_fraction(q, xa, xa + bx, za, za + bz, cfg.width);
        sum += f;
        sum2 += f * f;
        res.phi_min = std::min(res.phi_min, f);
        res.phi_max = std::max(res.phi_max, f);
      }
    const double nb = static_cast<double>(nbx) * nbz, mean = sum / nb;
    res.phi_spread = std::sqrt(std::max(0.0, sum2 / nb - mean * mean));
  }
  return res;
}

namespace {

// Fill frictions against the interior solid fraction they pack equal grains to: lattice insertion, e = 0.3
// while filling, true frictions restored before the rest check (pack_column). Measured on the tiny D1 column
// (periodic 5 d slab of d = 4 mm, 1654 grains, seed 1, every fill settled) with throwaway runs of
// pack_column() at these frictions (docs/dem.md "Packing"); 0.1 -> 0.61 is the default fill of every preset
// (0.6105 on this column, 0.610-0.613 on test_dem_packing's) and 0.02 -> 0.63 is test_dem_packing's column.
// Sliding friction alone saturates near 0.567 (mu = 1, 2, 5, 10: 0.5694, 0.5643, 0.5700, 0.5672, so +-0.003
// is the seed-to-seed scale); a little rolling resistance packs looser (mu_r = 0.02: 0.5612); mu_r >= 0.06
// packs looser still (0.548) but the fill no longer settles within max_fill_steps, so it is not used.
// Friction during the fill is the protocol of Silbert (2010, Soft Matter 6, 2918) and Farrell, Martini &
// Menon (2010, Soft Matter 6, 2925): frictional grains jam looser, towards random loose packing (~0.55).
struct FillPoint {
  double phi, mu, mu_r;
};
constexpr FillPoint fill_table[] = {
    {0.5612, 1.0, 0.02}, {0.5694, 1.0, 0.0}, {0.5718, 0.7, 0.0}, {0.5764, 0.5, 0.0},
    {0.5831, 0.35, 0.0}, {0.5975, 0.2, 0.0}, {0.610, 0.1, 0.0},  {0.630, 0.02, 0.0},
};

}  // namespace

FillFriction fill_friction_for(double phi_target, double size_spread) {
  // A size spread packs denser: + 0.25 s on mu keeps 0.61 at s = 0.2 (0.15 gives 0.6179 where 0.1 gives
  // 0.6227, test_dem_packing); the shift is calibrated at 0.61 only and applied at every target.
  const double spread_term = 0.25 * size_spread;
  constexpr auto n = std::size(fill_table);
  auto at = [&](const FillPoint& p) { return FillFriction{p.mu + spread_term, p.mu_r}; };
  if (phi_target <= fill_table[0].phi) return at(fill_table[0]);
  for (std::size_t i = 1; i < n; ++i) {
    const FillPoint a = fill_table[i - 1], b = fill_table[i];
    if (phi_target == b.phi) return at(b);  // the table's own points exactly (0.61 -> 0.1)
    if (phi_target < b.phi) {
      const double f = (phi_target - a.phi) / (b.phi - a.phi);
      return {a.mu + f * (b.mu - a.mu) + spread_term, a.mu_r + f * (b.mu_r - a.mu_r)};
    }
  }
  return at(fill_table[n - 1]);
}

PhiRange reachable_phi_range() {
  return {fill_table[0].phi, fill_table[std::size(fill_table) - 1].phi};
}

void save_packing(const std::string& path, const ParticleStore& p, double density) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("save_packing: cannot write " + path);
  const char magic[8] = {'G', 'F', 'P', 'A', 'C', 'K', '1', '\0'};
  f.write(magic, 8);
  const std::uint64_t n = p.size();
  f.write(reinterpret_cast<const char*>(&n), sizeof n);
  f.write(reinterpret_cast<const char*>(&density), sizeof density);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v[4] = {p.x[i], p.y[i], p.z[i], p.radius[i]};
    f.write(reinterpret_cast<const char*>(v), sizeof v);
    f.write(reinterpret_cast<const char*>(&p.id[i]), sizeof p.id[i]);
    f.write(reinterpret_cast<const char*>(&p.type[i]), sizeof p.type[i]);
    f.write(reinterpret_cast<const char*>(&p.color[i]), sizeof p.color[i]);
  }
  if (!f) throw std::runtime_error("save_packing: write failed for " + path);
}

ParticleStore load_packing(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("load_packing: cannot read " + path);
  char magic[8];
  f.read(magic, 8);
  if (!f || std::string(magic, 7) != "GFPACK1")
    throw std::runtime_error("load_packing: not a packing file: " + path);
  std::uint64_t n = 0;
  double density = 0.0;
  f.read(reinterpret_cast<char*>(&n), sizeof n);
  f.read(reinterpret_cast<char*>(&density), sizeof density);
  ParticleStore p;
  for (std::uint64_t i = 0; i < n; ++i) {
    double v[4];
    std::uint32_t pid;
    std::uint16_t type;
    std::int32_t color;
    f.read(reinterpret_cast<char*>(v), sizeof v);
    f.read(reinterpret_cast<char*>(&pid), sizeof pid);
    f.read(reinterpret_cast<char*>(&type), sizeof type);
    f.read(reinterpret_cast<char*>(&color), sizeof color);
    if (!f) throw std::runtime_error("load_packing: truncated file " + path);
    p.add(pid, {v[0], v[1], v[2]}, v[3], density, type, color);
  }
  return p;
}

}  // namespace grainflow::dem
