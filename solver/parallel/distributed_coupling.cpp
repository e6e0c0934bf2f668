#include "grainflow/solver/parallel/distributed_coupling.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include <omp.h>

#include "grainflow/solver/coupling/coupling_step.hpp"
#include "grainflow/solver/coupling/drag_models.hpp"
#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/mapping/sphere_volume_split.hpp"
#include "grainflow/solver/parallel/rank_grid.hpp"

namespace grainflow::parallel {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kCapacity = 64;  // cells of one axis a grain may overlap (as grain_cell_map.cpp)

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
double sphere_volume(double r) {
  return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

// Every rank's `values` added in rank order (the same on every rank, run to run).
template <std::size_t N>
std::array<double, N> rank_ordered_sums(MPI_Comm comm, const std::array<double, N>& values) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  std::vector<double> all(N * static_cast<std::size_t>(size));
  MPI_Allgather(values.data(), static_cast<int>(N), MPI_DOUBLE, all.data(), static_cast<int>(N), MPI_DOUBLE,
                comm);
  std::array<double, N> out{};
  for (int r = 0; r < size; ++r)
    for (std::size_t v = 0; v < N; ++v) out[v] += all[static_cast<std::size_t>(r) * N + v];
  return out;
}

}  // namespace

DistributedDemOptions coupled_dem_options(const CartesianDecomposition& dec, const fluid::Grid& whole) {
  DistributedDemOptions opt;
  auto planes = [&](int d) {
    const auto du = static_cast<std::size_t>(d);
    std::vector<double> out;
    for (int c : dec.splits(d)) out.push_back(whole.origin[du] + c * whole.h[du]);
    out.back() = whole.origin[du] + whole.n[du] * whole.h[du];
    return out;
  };
  opt.fixed_cuts_x = planes(0);
  opt.fixed_cuts_y = planes(1);
  opt.recut_every = 0;
  opt.held_force = true;
  return opt;
}

std::array<std::vector<int>, 2> cell_splits(const dem::DomainCuts& cuts, const fluid::Grid& whole) {
  std::array<std::vector<int>, 2> out;
  const std::vector<double>* planes[2] = {&cuts.x, &cuts.y};
  for (std::size_t d = 0; d < 2; ++d)
    for (double x : *planes[d])
      out[d].push_back(static_cast<int>(std::lround((x - whole.origin[d]) / whole.h[d])));
  return out;
}

DistributedCoupling::DistributedCoupling(DistributedDem& dem, fluid::FluidSolver& fluid,
                                         const CartesianDecomposition& dec, coupling::CouplingConfig cfg,
                                         bool start)
    : dem_(dem), fluid_(fluid), dec_(dec), cfg_(cfg), halo_(dec, fluid::kGhost) {
  if (!(cfg_.alpha_min > 0.0 && cfg_.alpha_min < 1.0))
    throw std::invalid_argument("coupling: alpha_min must lie in (0, 1)");
  if (!(cfg_.coupling_interval >= 0.0))
    throw std::invalid_argument("coupling: coupling_interval must be >= 0 s");
  if (!cfg_.move_grains)
    throw std::invalid_argument("coupling on ranks: fixed grains (move_grains = false) run on one process");
  if (dem_.rank() != dec_.rank() || dem_.px() != dec_.rank_grid().px || dem_.py() != dec_.rank_grid().py)
    throw std::invalid_argument(
        "coupling on ranks: the DEM's boxes are not the fluid's (build the DEM with coupled_dem_options)");
  const fluid::Grid& box = fluid_.grid();
  whole_ = box;
  whole_.origin = {0.0, 0.0, 0.0};
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    whole_.n[du] = dec_.global_cells()[du];
    periodic_[du] = dec_.periodic()[du];
    cut_[du] = (d == 0 ? dec_.rank_grid().px : d == 1 ? dec_.rank_grid().py : 1) > 1;
    if (box.n[du] != dec_.local_cells()[du] ||
        std::abs(box.origin[du] - dec_.lo()[du] * box.h[du]) > 1e-9 * std::max(1.0, box.h[du]))
      throw std::invalid_argument("coupling on ranks: the fluid solver is not on this rank's box");
  }
  af_field_ = fluid_.void_fraction();
  solid_ = ksum_ = af_field_;
  for (auto& f : fsum_) f = af_field_;
  for (auto& f : grad_) f = af_field_;
  if (start) initialize();
}

int DistributedCoupling::axis_cells(int d, double c, double r, long* index, double* fraction) const {
  const auto du = static_cast<std::size_t>(d);
  long first = 0;
  double raw[kCapacity];
  const int count = mapping::sphere_axis_split(c, r, whole_.origin[du], whole_.h[du], first, raw, kCapacity);
  const long n_all = whole_.n[du], n_box = fluid_.grid().n[du], lo = dec_.lo()[du];
  int distinct = 0;
  for (int a = 0; a < count; ++a) {
    long i = first + a;
    if (whole_.collapsed[du]) {
      i = 0;
    } else if (periodic_[du]) {
      i = ((i % n_all) + n_all) % n_all - lo;
      if (cut_[du]) {
        if (i < -fluid::kGhost) i += n_all;
        if (i >= n_box + fluid::kGhost) i -= n_all;
      }
    } else {
      i = std::clamp<long>(i, 0, n_all - 1) - lo;
    }
    if (i < -fluid::kGhost || i >= n_box + fluid::kGhost) {
      std::ostringstream s;
      s << "coupling on ranks: a grain at " << c << " m along axis " << d << " overlaps cell " << i + lo
        << ", beyond the halo of the box of cells [" << lo << ", " << lo + n_box << ")";
      throw std::logic_error(s.str());
    }
    distinct = coupling::add_axis_cell(i, raw[a], index, fraction, distinct);
  }
  return distinct;
}

void DistributedCoupling::map_grains() {
  const dem::Engine* engine = dem_.local_engine();
  const std::vector<std::uint32_t>& slots = dem_.owned_slots();
  offset_.assign(slots.size() + 1, 0);
  cell_.clear();
  weight_.clear();
  solid_.fill(0.0);
  double grain_volume = 0.0;
  long idx[3][kCapacity];
  double frac[3][kCapacity];
  for (std::size_t k = 0; k < slots.size(); ++k) {
    const dem::ParticleStore& p = engine->particles();
    const std::size_t s = slots[k];
    const double r = p.radius[s];
    const double pos[3] = {p.x[s], p.y[s], p.z[s]};
    int count[3];
    for (int d = 0; d < 3; ++d) count[d] = axis_cells(d, pos[d], r, idx[d], frac[d]);
    const double vp = sphere_volume(r);
    grain_volume += vp;
    for (int c = 0; c < count[2]; ++c)
      for (int b = 0; b < count[1]; ++b)
        for (int a = 0; a < count[0]; ++a) {
          const std::size_t q = solid_.index(static_cast<int>(idx[0][a]), static_cast<int>(idx[1][b]),
                                             static_cast<int>(idx[2][c]));
          const double w = frac[0][a] * frac[1][b] * frac[2][c];
          cell_.push_back(static_cast<std::uint32_t>(q));
          weight_.push_back(w);
          solid_.raw()[q] += vp * w;
        }
    offset_[k + 1] = static_cast<std::uint32_t>(cell_.size());
  }
  halo_.accumulate_cells(solid_);
  const fluid::Grid& g = fluid_.grid();
  const double vc = g.cell_volume();
  alpha_f_.resize(static_cast<std::size_t>(g.cells()));
  coupling::VoidFractionStats s;
  double clipped_cells = 0.0;
  std::size_t c = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i, ++c) {
        const double solid = solid_(i, j, k);
        s.mapped_volume += solid;
        const double raw = 1.0 - solid / vc;
        s.min_raw = std::min(s.min_raw, raw);
        double a = raw;
        if (raw < cfg_.alpha_min) {
          s.clipped_volume += (cfg_.alpha_min - raw) * vc;
          clipped_cells += 1.0;
          a = cfg_.alpha_min;
        }
        alpha_f_[c] = a;
        af_field_(i, j, k) = a;
      }
  halo_.exchange_cells(af_field_);
  const auto sums =
      rank_ordered_sums<4>(dec_.comm(), {grain_volume, s.mapped_volume, s.clipped_volume, clipped_cells});
  MPI_Allreduce(MPI_IN_PLACE, &s.min_raw, 1, MPI_DOUBLE, MPI_MIN, dec_.comm());
  s.grain_volume = sums[0];
  s.mapped_volume = sums[1];
  s.clipped_volume = sums[2];
  s.clipped_cells = static_cast<std::size_t>(sums[3]);
  vf_stats_ = s;
}

void DistributedCoupling::initialize() {
  map_grains();
  fluid_.set_void_fraction_now(af_field_);
  update_grain_forces();
}

void DistributedCoupling::resume(const coupling::MomentumLedger& ledger, const coupling::CouplingCost& cost) {
  map_grains();
  ledger_ = ledger;
  cost_ = cost;
}

void DistributedCoupling::update_grain_forces() {
  const fluid::Grid& g = fluid_.grid();
  // The cell pressure gradients of the box's cells (total grad P, plus the imposed one), then their halo.
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) {
        const fluid::Vec3 v = fluid_.cell_pressure_gradient(i, j, k);
        for (int d = 0; d < 3; ++d)
          grad_[static_cast<std::size_t>(d)](i, j, k) =
              v[static_cast<std::size_t>(d)] + cfg_.imposed_pressure_gradient[static_cast<std::size_t>(d)];
      }
  for (auto& f : grad_) halo_.exchange_cells(f);
  dem::Engine* engine = dem_.local_engine();
  if (!engine) return;
  dem::ParticleStore& p = engine->particles();
  const std::vector<std::uint32_t>& slots = dem_.owned_slots();
  const long n = static_cast<long>(slots.size());
  const int threads = engine->config().threads > 0 ? engine->config().threads : omp_get_max_threads();
  const double* af = af_field_.data();
  const double* gx = grad_[0].data();
  const double* gy = grad_[1].data();
  const double* gz = grad_[2].data();
  coupling::with_drag_model(cfg_.drag_model, [&](auto law) {
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long kk = 0; kk < n; ++kk) {
      const auto k = static_cast<std::size_t>(kk);
      const std::size_t i = slots[k];
      double alpha = 0.0;
      fluid::Vec3 gp{0.0, 0.0, 0.0};
      for (std::uint32_t e = offset_[k]; e < offset_[k + 1]; ++e) {
        const double w = weight_[e];
        const std::uint32_t q = cell_[e];
        alpha += w * af[q];
        gp[0] += w * gx[q];
        gp[1] += w * gy[q];
        gp[2] += w * gz[q];
      }
      coupling::set_held_fluid_force(law, p, i, alpha, gp, fluid_);
    }
  });
}

long DistributedCoupling::choose_substeps(double max_dt) {
  const bool adaptive = cfg_.coupling_interval <= 0.0;
  // The fluid's limits are over all boxes (FluidSolver's reductions), the speed over all ranks.
  return coupling::choose_substeps(fluid_, cfg_, dem_.dt(), adaptive ? dem_.max_speed() : 0.0, max_dt);
}

coupling::CouplingStepReport DistributedCoupling::step(double max_dt) {
  return step_substeps(choose_substeps(max_dt));
}

coupling::CouplingStepReport DistributedCoupling::step_substeps(long substeps) {
  coupling::CouplingStepReport rep;
  rep.substeps = static_cast<int>(substeps);
  rep.dt = static_cast<double>(substeps) * dem_.dt();

  // 1. DEM sub-steps with the held fluid forces.
  auto t0 = Clock::now();
  if (const dem::Engine* engine = dem_.local_engine()) {
    const dem::ParticleStore& p = engine->particles();
    for (std::uint32_t i : dem_.owned_slots()) {
      ledger_.pressure_on_grains[0] += p.ex[i] * rep.dt;
      ledger_.pressure_on_grains[1] += p.ey[i] * rep.dt;
      ledger_.pressure_on_grains[2] += p.ez[i] * rep.dt;
    }
  }
  dem_.run(static_cast<std::uint64_t>(std::max(rep.substeps, 0)));
  cost_.dem_s += seconds_since(t0);

  // 2. Grains -> fluid.
  t0 = Clock::now();
  map_grains();
  rep.void_fraction = vf_stats_;
  cost_.void_fraction_s += seconds_since(t0);

  t0 = Clock::now();
  ksum_.fill(0.0);
  for (auto& f : fsum_) f.fill(0.0);
  if (dem::Engine* engine = dem_.local_engine()) {
    dem::ParticleStore& p = engine->particles();
    const std::vector<std::uint32_t>& slots = dem_.owned_slots();
    for (std::size_t k = 0; k < slots.size(); ++k) {
      const std::size_t i = slots[k];
      const double imp[3] = {p.held_impulse_x[i], p.held_impulse_y[i], p.held_impulse_z[i]};
      for (int d = 0; d < 3; ++d) ledger_.drag_on_grains[static_cast<std::size_t>(d)] += imp[d];
      for (std::uint32_t e = offset_[k]; e < offset_[k + 1]; ++e) {
        const double w = weight_[e];
        const std::uint32_t q = cell_[e];
        ksum_.raw()[q] += w * p.held_beta[i];
        for (std::size_t d = 0; d < 3; ++d) fsum_[d].raw()[q] += w * imp[d];
      }
      p.held_impulse_x[i] = p.held_impulse_y[i] = p.held_impulse_z[i] = 0.0;
    }
  }
  halo_.accumulate_cells(ksum_);
  for (auto& f : fsum_) halo_.accumulate_cells(f);
  std::vector<fluid::Vec3> u_before;
  const auto k_of = [&](std::size_t, int i, int j, int k) { return ksum_(i, j, k); };
  coupling::set_particle_sources(
      fluid_, cfg_, rep.dt, alpha_f_, k_of,
      [&](std::size_t, int i, int j, int k, int d) { return fsum_[static_cast<std::size_t>(d)](i, j, k); },
      u_before, ledger_);
  cost_.forces_s += seconds_since(t0);

  // 3. VOF + PISO on the boxes.
  t0 = Clock::now();
  fluid_.set_void_fraction(af_field_);
  rep.fluid = fluid_.step(rep.dt);
  cost_.fluid_s += seconds_since(t0);

  // 4. Fluid -> grains.
  t0 = Clock::now();
  coupling::add_implicit_correction(fluid_, rep.dt, k_of, u_before, ledger_);
  update_grain_forces();
  cost_.forces_s += seconds_since(t0);
  return rep;
}

int DistributedCoupling::advance_to(double t_end, double max_dt, const std::function<bool()>& keep_going) {
  std::function<bool()> shared;  // rank 0's answer on every rank
  if (keep_going)
    shared = [&] {
      int go = dec_.rank() == 0 ? (keep_going() ? 1 : 0) : 0;
      MPI_Bcast(&go, 1, MPI_INT, 0, dec_.comm());
      return go != 0;
    };
  return coupling::advance_coupled_to(
      fluid_, dem_.dt(), t_end, [&] { return choose_substeps(max_dt); }, [&](long n) { step_substeps(n); },
      shared);
}

coupling::MomentumLedger DistributedCoupling::ledger() const {
  std::array<double, 12> mine{};
  const fluid::Vec3* parts[4] = {&ledger_.drag_on_grains, &ledger_.drag_source_on_fluid,
                                 &ledger_.implicit_correction, &ledger_.pressure_on_grains};
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t d = 0; d < 3; ++d) mine[3 * k + d] = (*parts[k])[d];
  const std::array<double, 12> all = rank_ordered_sums<12>(dec_.comm(), mine);
  coupling::MomentumLedger out;
  fluid::Vec3* outs[4] = {&out.drag_on_grains, &out.drag_source_on_fluid, &out.implicit_correction,
                          &out.pressure_on_grains};
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t d = 0; d < 3; ++d) (*outs[k])[d] = all[3 * k + d];
  return out;
}

}  // namespace grainflow::parallel
