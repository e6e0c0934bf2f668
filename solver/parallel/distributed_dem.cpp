#include "grainflow/solver/parallel/distributed_dem.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include <omp.h>

#include "grainflow/solver/dem/quench.hpp"
#include "grainflow/solver/parallel/rank_grid.hpp"
#include "grainflow/solver/parallel/rank_ordered_sum.hpp"

namespace grainflow::parallel {

namespace {
constexpr int kGhostTag = 7411;
constexpr std::size_t kGhostValues = 15;  // x, v, w, F, T

// Every rank throws std::invalid_argument(message) when rank 0's message is not empty.
void throw_if_root_failed(MPI_Comm comm, int rank, const std::string& message) {
  int length = rank == 0 ? static_cast<int>(message.size()) : 0;
  MPI_Bcast(&length, 1, MPI_INT, 0, comm);
  if (length == 0) return;
  std::string text = rank == 0 ? message : std::string(static_cast<std::size_t>(length), ' ');
  MPI_Bcast(text.data(), length, MPI_CHAR, 0, comm);
  throw std::invalid_argument(text);
}

// (id, slot) of every grain of p, ordered by id (sorted as one 64-bit key each).
std::vector<std::pair<std::uint32_t, std::uint32_t>> id_index(const dem::ParticleStore& p) {
  std::vector<std::uint64_t> keys(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) keys[i] = (std::uint64_t{p.id[i]} << 32) | i;
  std::sort(keys.begin(), keys.end());
  std::vector<std::pair<std::uint32_t, std::uint32_t>> idx(p.size());
  for (std::size_t i = 0; i < keys.size(); ++i)
    idx[i] = {static_cast<std::uint32_t>(keys[i] >> 32), static_cast<std::uint32_t>(keys[i])};
  return idx;
}

std::int64_t find_slot(const std::vector<std::pair<std::uint32_t, std::uint32_t>>& idx, std::uint32_t id) {
  const auto it = std::lower_bound(idx.begin(), idx.end(), std::make_pair(id, std::uint32_t{0}));
  return it != idx.end() && it->first == id ? static_cast<std::int64_t>(it->second) : -1;
}

// Distance from v to the interval [lo, hi] (0 inside).
double interval_distance(double v, double lo, double hi) {
  return std::max({0.0, lo - v, v - hi});
}

// Index of the slab [planes[k], planes[k + 1]) holding v (clamped to the first and last).
int slab_of(const std::vector<double>& planes, double v) {
  const auto it = std::upper_bound(planes.begin() + 1, planes.end() - 1, v);
  return static_cast<int>(it - (planes.begin() + 1));
}

// Counts and displacements of an all-to-all of per-rank buffers.
struct Layout {
  std::vector<int> counts, displs;
  int total = 0;
};
Layout layout_of(const std::vector<int>& counts);

// Every rank's `mine` on rank 0 in `all`, one after the other in rank order (`l` their places, l.total the
// values; `all` only grows, so its memory is reused from one gather to the next).
void gather_on_root(MPI_Comm comm, int rank, int size, const std::vector<double>& mine, Layout& l,
                    std::vector<double>& all) {
  const int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size));
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  l = layout_of(counts);
  if (rank == 0 && all.size() < static_cast<std::size_t>(l.total))
    all.resize(static_cast<std::size_t>(l.total));
  MPI_Gatherv(mine.data(), count, MPI_DOUBLE, all.data(), l.counts.data(), l.displs.data(), MPI_DOUBLE, 0,
              comm);
}

Layout layout_of(const std::vector<int>& counts) {
  Layout l;
  l.counts = counts;
  l.displs.resize(counts.size());
  for (std::size_t r = 0; r < counts.size(); ++r) {
    l.displs[r] = l.total;
    l.total += counts[r];
  }
  return l;
}
}  // namespace

DistributedDem::DistributedDem(MPI_Comm comm, const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                               const dem::ParticleStore& grains, const DistributedDemOptions& opt)
    : opt_(opt) {
  join(comm);
  set_up(cfg, mats, rank_ == 0 ? &grains : nullptr);
  GrainSet set;
  set.wall_slots = wall_slots_;
  if (held_) set.grains.enable_held_force();
  if (rank_ == 0) {
    set.grains = grains;
    set.wall.assign(grains.size() * wall_slots_, dem::ContactHistory{});
    if (held_ && !set.grains.held_force_enabled()) set.grains.enable_held_force();
  }
  std::vector<double> xyw;
  for (std::size_t i = 0; i < set.grains.size(); ++i)
    xyw.insert(xyw.end(), {set.grains.x[i], set.grains.y[i], static_cast<double>(set.grains.id[i]), 1.0});
  if (!fixed_cuts()) recut(xyw);
  distribute(set, set.grains, true);
}

DistributedDem::DistributedDem(MPI_Comm comm, const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                               const dem::EngineState& state, const DistributedDemOptions& opt)
    : opt_(opt) {
  join(comm);
  dem::EngineConfig c = cfg;
  if (rank_ == 0) {
    c.dt = state.dt;
    c.dt_rayleigh_fraction = 0.0;
  }
  set_up(c, mats, rank_ == 0 ? &state.particles : nullptr);
  std::string error;
  if (rank_ == 0 && state.wall_slots != wall_slots_)
    error = "distributed DEM: the state has " + std::to_string(state.wall_slots) +
            " wall slots per grain, this tank " + std::to_string(wall_slots_);
  throw_if_root_failed(comm_, rank_, error);
  // The clock: time and gate of the state.
  double t = rank_ == 0 ? state.time : 0.0;
  MPI_Bcast(&t, 1, MPI_DOUBLE, 0, comm_);
  time_ = t;
  dem::GateConfig g = rank_ == 0 ? state.gate : dem::GateConfig{};
  MPI_Bcast(&g, sizeof g, MPI_BYTE, 0, comm_);
  gate_ = g;
  GrainSet set;
  set.wall_slots = wall_slots_;
  if (held_) set.grains.enable_held_force();
  std::vector<double> xyw;
  if (rank_ == 0) {
    set = grain_set_of(state);
    if (held_ && !set.grains.held_force_enabled()) set.grains.enable_held_force();
    for (std::size_t i = 0; i < set.grains.size(); ++i) {
      const double row =
          i + 1 < state.nl_offsets.size() ? state.nl_offsets[i + 1] - state.nl_offsets[i] : 0.0;
      xyw.insert(xyw.end(),
                 {set.grains.x[i], set.grains.y[i], static_cast<double>(set.grains.id[i]), 1.0 + row});
    }
  }
  if (!fixed_cuts()) recut(xyw);
  distribute(set, set.grains, false);
}

void DistributedDem::join(MPI_Comm comm) {
  MPI_Comm_dup(comm, &comm_);  // a message space of its own
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

DistributedDem::~DistributedDem() {
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
}

void DistributedDem::set_up(const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                            const dem::ParticleStore* root) {
  mats_ = mats;
  cfg_ = cfg;
  // On rank 0: the time step resolved from all grains and the engine's pre-flight errors, shared.
  std::string error;
  double values[5] = {0.0, 0.0, 0.0, 0.0, 0.0};  // dt, r_max, held, the grains' extent in x and in y
  if (rank_ == 0) {
    try {
      cfg_ = dem::resolve_time_step(cfg, mats, *root);
      const dem::Preflight pf = dem::preflight(cfg_, mats, *root);
      for (const auto& e : pf.errors)
        error += (error.empty() ? "DEM engine: invalid settings:\n  - " : "\n  - ") + e;
    } catch (const std::exception& e) {
      error = e.what();
    }
    values[0] = cfg_.dt;
    for (double r : root->radius) values[1] = std::max(values[1], r);
    values[2] = root->held_force_enabled() ? 1.0 : 0.0;
    if (root->size() > 0) {
      const auto [x0, x1] = std::minmax_element(root->x.begin(), root->x.end());
      const auto [y0, y1] = std::minmax_element(root->y.begin(), root->y.end());
      values[3] = *x1 - *x0;
      values[4] = cfg_.tank.periodic_y ? cfg_.tank.width : *y1 - *y0;
    }
  }
  throw_if_root_failed(comm_, rank_, error);
  MPI_Bcast(values, 5, MPI_DOUBLE, 0, comm_);
  cfg_.dt = values[0];
  cfg_.dt_rayleigh_fraction = 0.0;
  held_ = values[2] != 0.0 || opt_.held_force;
  wall_slots_ = dem::tank_planes(cfg_.tank).size() + 1;
  ghost_width_ = 2.0 * values[1] + cfg_.skin;
  cfg_.min_cell_size = ghost_width_;  // every rank's cells those of one rank (engine.hpp)
  cfg_.chunks_on_cell_slices = opt_.chunks_on_cell_slices;
  cfg_.reorder_ids_within_cells = true;  // a rank's order after a migration in place (engine.hpp)
  gate_ = cfg_.gate;
  // The rank grid: requested, or the least cut area over the grains' extent (the cuts follow the grains, so
  // their boxes split that extent, not the tank), both measured in ghost widths; over the tank where the
  // grains' extent holds too few ghost widths for the ranks.
  auto in_ghost_widths = [this](double a) { return std::max(1, static_cast<int>(a / ghost_width_)); };
  const std::array<int, 3> tank{in_ghost_widths(cfg_.tank.length), in_ghost_widths(cfg_.tank.width), 1};
  RankGrid grid;
  if (fixed_cuts()) {
    use_fixed_cuts();
    return;
  }
  if (opt_.px != 0 || opt_.py != 0) {
    grid = checked_rank_grid({opt_.px, opt_.py}, size_, tank);
  } else {
    try {
      grid = choose_rank_grid(size_, {in_ghost_widths(values[3]), in_ghost_widths(values[4]), 1});
    } catch (const std::invalid_argument&) {
      grid = choose_rank_grid(size_, tank);
    }
  }
  cut_opt_ = dem::DomainCutOptions{grid.px, grid.py, ghost_width_, 0.0};
  cuts_ = dem::equal_cuts(cfg_.tank, cut_opt_);
}

bool DistributedDem::fixed_cuts() const {
  return !opt_.fixed_cuts_x.empty() || !opt_.fixed_cuts_y.empty();
}

void DistributedDem::use_fixed_cuts() {
  auto check = [this](const std::vector<double>& planes, double extent, const char* axis) {
    if (planes.size() < 2 || std::abs(planes.front()) > 1e-12 * extent ||
        std::abs(planes.back() - extent) > 1e-9 * extent)
      throw std::invalid_argument(std::string("distributed DEM: the fixed cuts along ") + axis +
                                  " must run from 0 to the tank's extent " + std::to_string(extent) + " m");
    for (std::size_t k = 0; k + 1 < planes.size(); ++k)
      if (planes.size() > 2 && !(planes[k + 1] - planes[k] >= ghost_width_))
        throw std::invalid_argument(
            std::string("distributed DEM: a box along ") + axis + " is " +
            std::to_string(planes[k + 1] - planes[k]) +
            " m wide, less than the ghost width 2 r_max + skin = " + std::to_string(ghost_width_) + " m");
  };
  dem::DomainCuts cuts;
  cuts.x = opt_.fixed_cuts_x.empty() ? std::vector<double>{0.0, cfg_.tank.length} : opt_.fixed_cuts_x;
  cuts.y = opt_.fixed_cuts_y.empty() ? std::vector<double>{0.0, cfg_.tank.width} : opt_.fixed_cuts_y;
  check(cuts.x, cfg_.tank.length, "x");
  check(cuts.y, cfg_.tank.width, "y");
  if (cuts.px() * cuts.py() != size_)
    throw std::invalid_argument("distributed DEM: " + std::to_string(cuts.px()) + " x " +
                                std::to_string(cuts.py()) + " fixed boxes for " + std::to_string(size_) +
                                " ranks");
  cut_opt_ = dem::DomainCutOptions{cuts.px(), cuts.py(), ghost_width_, 0.0};
  cuts_ = std::move(cuts);
}

std::size_t DistributedDem::ghosts() const {
  std::size_t n = 0;
  for (const Partner& p : recv_) n += p.ids.size();
  return n;
}

void DistributedDem::destinations(double x, double y, std::vector<int>& out) const {
  destinations(cuts_, x, y, out);
}

void DistributedDem::destinations(const dem::DomainCuts& cuts, double x, double y,
                                  std::vector<int>& out) const {
  out.clear();
  const int py = cuts.py();
  const int owner_box = cuts.box_of(x, y);  // ix + px iy
  const int ox = owner_box % cuts.px(), oy = owner_box / cuts.px();
  const int owner = ox * py + oy;
  out.push_back(owner);
  const double g = ghost_width_, w = cfg_.tank.width;
  const int ix0 = slab_of(cuts.x, x - g), ix1 = slab_of(cuts.x, x + g);
  for (int ix = ix0; ix <= ix1; ++ix) {
    if (!(interval_distance(x, cuts.x[static_cast<std::size_t>(ix)],
                            cuts.x[static_cast<std::size_t>(ix) + 1]) < g))
      continue;
    const std::vector<double>& planes = cuts.y_of_slab(ix);
    for (int iy = 0; iy < py; ++iy) {
      const double lo = planes[static_cast<std::size_t>(iy)], hi = planes[static_cast<std::size_t>(iy) + 1];
      double dy = interval_distance(y, lo, hi);
      if (cfg_.tank.periodic_y && py > 1)
        dy = std::min({dy, interval_distance(y - w, lo, hi), interval_distance(y + w, lo, hi)});
      const int r = ix * py + iy;
      if (dy < g && r != owner) out.push_back(r);
    }
  }
}

void DistributedDem::recut(const std::vector<double>& xyw) {
  cuts_ = balanced_cuts_over_ranks(xyw, cut_opt_, opt_.cuts_per_slab);
  ++stats_.recuts;
  migrations_since_recut_ = 0;
}

dem::DomainCuts DistributedDem::balanced_cuts_over_ranks(const std::vector<double>& xyw,
                                                         const dem::DomainCutOptions& opt,
                                                         bool per_slab) const {
  dem::WorkHistograms h = dem::work_histograms(cfg_.tank, ghost_width_ / 16.0);
  for (std::size_t k = 0; k + 3 < xyw.size(); k += 4) dem::add_work(h, xyw[k], xyw[k + 1], xyw[k + 3]);
  // The work is whole numbers (1 + list entries): the sums are exact, the same in any order.
  std::vector<double> bins(h.x);
  bins.insert(bins.end(), h.y.begin(), h.y.end());
  MPI_Allreduce(MPI_IN_PLACE, bins.data(), static_cast<int>(bins.size()), MPI_DOUBLE, MPI_SUM, comm_);
  std::copy_n(bins.begin(), h.x.size(), h.x.begin());
  std::copy(bins.begin() + static_cast<std::ptrdiff_t>(h.x.size()), bins.end(), h.y.begin());
  dem::DomainCuts brick = dem::histogram_cuts(h, cfg_.tank, opt);
  if (!per_slab || brick.px() < 2 || brick.py() < 2) return brick;
  // Each x slab's work along y, summed over the ranks in one flat array (slab after slab).
  const std::size_t ny = h.y.size();
  std::vector<std::vector<double>> slab_bins(static_cast<std::size_t>(brick.px()),
                                             std::vector<double>(ny, 0.0));
  for (std::size_t k = 0; k + 3 < xyw.size(); k += 4)
    dem::add_slab_work(slab_bins, brick, h, xyw[k], xyw[k + 1], xyw[k + 3]);
  std::vector<double> flat;
  flat.reserve(slab_bins.size() * ny);
  for (const auto& b : slab_bins) flat.insert(flat.end(), b.begin(), b.end());
  MPI_Allreduce(MPI_IN_PLACE, flat.data(), static_cast<int>(flat.size()), MPI_DOUBLE, MPI_SUM, comm_);
  for (std::size_t ix = 0; ix < slab_bins.size(); ++ix)
    std::copy_n(flat.begin() + static_cast<std::ptrdiff_t>(ix * ny), ny, slab_bins[ix].begin());
  return dem::per_slab_cuts(std::move(brick), slab_bins, h.bin_y, cfg_.tank, opt);
}

double DistributedDem::work_imbalance() const {
  const std::vector<double> work = owned_work();
  double mine = 0.0;
  for (double w : work) mine += w;
  std::vector<double> per_rank(static_cast<std::size_t>(size_));
  MPI_Allgather(&mine, 1, MPI_DOUBLE, per_rank.data(), 1, MPI_DOUBLE, comm_);
  return dem::imbalance(per_rank);
}

dem::DomainCuts DistributedDem::balanced_cuts_now(double min_width, double snap, bool per_slab) const {
  const std::vector<double> work = owned_work();
  std::vector<double> xyw;
  xyw.reserve(4 * work.size());
  if (engine_) {
    const dem::ParticleStore& p = engine_->particles();
    for (std::size_t k = 0; k < owned_slot_.size(); ++k) {
      const std::uint32_t s = owned_slot_[k];
      xyw.insert(xyw.end(), {p.x[s], p.y[s], static_cast<double>(p.id[s]), work[k]});
    }
  }
  dem::DomainCutOptions opt = cut_opt_;
  opt.min_width = std::max(min_width, ghost_width_);
  opt.snap = snap;
  return balanced_cuts_over_ranks(xyw, opt, per_slab);
}

void DistributedDem::set_fixed_cuts(std::vector<double> x, std::vector<double> y) {
  if (!fixed_cuts()) throw std::logic_error("distributed DEM: set_fixed_cuts on cuts that follow the work");
  opt_.fixed_cuts_x = std::move(x);
  opt_.fixed_cuts_y = std::move(y);
  use_fixed_cuts();
  ++stats_.recuts;
  migrate();
  migrate_next_ = false;
}

void DistributedDem::measure_imbalance(const std::vector<double>& owned_work) {
  double mine = 0.0;
  for (double w : owned_work) mine += w;
  std::vector<double> per_rank(static_cast<std::size_t>(size_));
  MPI_Allgather(&mine, 1, MPI_DOUBLE, per_rank.data(), 1, MPI_DOUBLE, comm_);
  stats_.imbalance = dem::imbalance(per_rank);
  if (stats_.imbalance > stats_.worst_imbalance) {
    stats_.worst_imbalance = stats_.imbalance;
    stats_.worst_imbalance_time = time_;
  }
}

std::vector<double> DistributedDem::owned_work() const {
  std::vector<double> out;
  if (!engine_) return out;
  const std::vector<double> work = dem::grain_work(engine_->neighbors(), engine_->particles().size());
  out.reserve(owned_slot_.size());
  for (std::uint32_t s : owned_slot_) out.push_back(work[s]);
  return out;
}

void DistributedDem::owned_set(GrainSet& set) const {
  clear_grains(set);
  set.wall_slots = wall_slots_;
  if (held_ && !set.grains.held_force_enabled()) set.grains.enable_held_force();
  if (!engine_) return;
  const dem::ParticleStore& p = engine_->particles();
  append_grains_at(p, owned_slot_, set);
  set.wall.resize(owned_slot_.size() * wall_slots_);
  for (std::size_t k = 0; k < owned_slot_.size(); ++k)
    for (std::size_t w = 0; w < wall_slots_; ++w) {
      const dem::ContactHistory h = engine_->wall_history_at(owned_slot_[k], w);
      set.wall[k * wall_slots_ + w] = h.empty() ? dem::ContactHistory{} : h;  // as a record reads it
    }
  // The touching contacts whose lower id this rank owns, from the engine's list (its rows are the slots;
  // owned_mask_ is per slot, kept by map_slots() through the engine's reorders).
  const dem::NeighborList& nl = engine_->neighbors();
  for (std::size_t i = 0; i < nl.rows(); ++i)
    for (std::uint32_t k = nl.begin(i); k < nl.end(i); ++k) {
      if (nl.history_empty(k)) continue;
      const std::uint32_t j = nl.neighbor(k);
      const bool row_lower = p.id[i] < p.id[j];
      if (!owned_mask_[row_lower ? i : j]) continue;
      set.contacts.push_back(row_lower ? ContactRecord{p.id[i], p.id[j], nl.history(k)}
                                       : ContactRecord{p.id[j], p.id[i], negated(nl.history(k))});
    }
}

void DistributedDem::distribute(const GrainSet& owned, const dem::ParticleStore& positions, bool fresh) {
  const auto R = static_cast<std::size_t>(size_);
  // Where each owned grain goes (its new owner first, then the ranks that keep it as a ghost).
  const std::size_t n = owned.grains.size();
  // Destinations of grain i: dest[dest_at[i], dest_at[i + 1]).
  std::vector<int> dest, d;
  std::vector<std::size_t> dest_at(n + 1, 0);
  dest.reserve(n + n / 4);
  for (std::size_t i = 0; i < n; ++i) {
    destinations(owned.grains.x[i], owned.grains.y[i], d);
    dest.insert(dest.end(), d.begin(), d.end());
    dest_at[i + 1] = dest.size();
  }
  const auto owned_idx = id_index(owned.grains);
  const auto pos_idx = id_index(positions);
  // Per destination rank, the indices of the grains and contacts it receives (4 bytes each, where a copy of
  // their records would be 200-260); the send buffer is then written rank by rank.
  grains_to_.resize(R);
  contacts_to_.resize(R);
  std::vector<int> grain_count(R, 0), contact_count(R, 0);
  for (const int r : dest) ++grain_count[static_cast<std::size_t>(r)];
  for (std::size_t r = 0; r < R; ++r) {
    grains_to_[r].clear();
    grains_to_[r].reserve(static_cast<std::size_t>(grain_count[r]));
    contacts_to_[r].clear();
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = dest_at[i]; k < dest_at[i + 1]; ++k)
      grains_to_[static_cast<std::size_t>(dest[k])].push_back(static_cast<std::uint32_t>(i));
  // A contact goes where both its grains go. Its lower id a is owned here; b is owned here too or a ghost
  // whose position this rank holds.
  std::vector<int>& db = d;
  for (std::size_t ci = 0; ci < owned.contacts.size(); ++ci) {
    const ContactRecord& c = owned.contacts[ci];
    const std::int64_t ia = find_slot(owned_idx, c.a);
    if (ia < 0) continue;
    const std::int64_t ib = find_slot(owned_idx, c.b);
    if (ib >= 0) {
      const auto b = static_cast<std::size_t>(ib);
      db.assign(dest.begin() + static_cast<std::ptrdiff_t>(dest_at[b]),
                dest.begin() + static_cast<std::ptrdiff_t>(dest_at[b + 1]));
    } else {
      const std::int64_t pb = find_slot(pos_idx, c.b);
      if (pb < 0) continue;  // the partner is not here: not a contact of an owned grain (cannot happen)
      destinations(positions.x[static_cast<std::size_t>(pb)], positions.y[static_cast<std::size_t>(pb)], db);
    }
    const auto a = static_cast<std::size_t>(ia);
    for (std::size_t k = dest_at[a]; k < dest_at[a + 1]; ++k) {
      const int r = dest[k];
      if (std::find(db.begin(), db.end(), r) != db.end()) {
        contacts_to_[static_cast<std::size_t>(r)].push_back(static_cast<std::uint32_t>(ci));
        ++contact_count[static_cast<std::size_t>(r)];
      }
    }
  }
  // One block per destination: grain count, grain records, contact count, contact records.
  std::vector<double>& send = send_buffer_;
  send.clear();
  std::vector<int> send_counts(R);
  for (std::size_t r = 0; r < R; ++r) {
    const std::size_t before = send.size();
    send.push_back(grain_count[r]);
    for (const std::uint32_t i : grains_to_[r])
      append_grain(owned.grains, i, owned.wall.data() + i * wall_slots_, wall_slots_, send);
    send.push_back(contact_count[r]);
    for (const std::uint32_t ci : contacts_to_[r]) append_contact(owned.contacts[ci], send);
    send_counts[r] = static_cast<int>(send.size() - before);
  }
  for (std::size_t r = 0; r < R; ++r)
    if (static_cast<int>(r) != rank_)
      stats_.migration_grains_sent += static_cast<std::uint64_t>(grain_count[r]);
  std::vector<int> recv_counts(R);
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_);
  const Layout sl = layout_of(send_counts), rl = layout_of(recv_counts);
  std::vector<double>& recv = recv_buffer_;
  recv.resize(static_cast<std::size_t>(rl.total));
  MPI_Alltoallv(send.data(), sl.counts.data(), sl.displs.data(), MPI_DOUBLE, recv.data(), rl.counts.data(),
                rl.displs.data(), MPI_DOUBLE, comm_);
  GrainSet& local = local_;  // its arrays keep their memory from one migration to the next
  clear_grains(local);
  local.wall_slots = wall_slots_;
  if (held_ && !local.grains.held_force_enabled()) local.grains.enable_held_force();
  std::size_t incoming = 0;
  for (std::size_t r = 0; r < R; ++r)
    if (recv_counts[r] > 0)
      incoming += static_cast<std::size_t>(recv[static_cast<std::size_t>(rl.displs[r])]);
  reserve_grains(local, incoming);
  for (std::size_t r = 0; r < R; ++r) read_grain_block(recv.data() + rl.displs[r], local);
  plan_ghosts(local.grains);
  // This rank's engine over its grains: the same engine again where it has one (its arrays keep their
  // memory), a new one otherwise.
  if (local.grains.size() == 0) {
    engine_.reset();
  } else if (fresh) {
    std::vector<std::uint8_t> ghost;
    if (opt_.ghost_pairs_left_out) {
      ghost.resize(local.grains.size());
      for (std::size_t i = 0; i < ghost.size(); ++i)
        ghost[i] = std::binary_search(owned_ids_.begin(), owned_ids_.end(), local.grains.id[i]) ? 0 : 1;
    }
    engine_ = std::make_unique<dem::Engine>(cfg_, mats_, std::move(local.grains), std::move(ghost));
  } else {
    dem::EngineState clock;
    clock.gate = gate_;
    clock.time = time_;
    clock.dt = cfg_.dt;
    if (engine_) clock.stats = engine_->stats();
    fill_engine_state(local, clock, state_);
    if (engine_)
      engine_->replace_state(state_);
    else
      engine_ = std::make_unique<dem::Engine>(cfg_, mats_, state_);
  }
  finish_migration(fresh);
}

void DistributedDem::plan_ghosts(const dem::ParticleStore& held) {
  // The ghost plans, from the positions of this migration: every rank computes a grain's owner and ghost
  // ranks from the same position and cuts.
  const auto R = static_cast<std::size_t>(size_);
  std::vector<int> d;
  send_.clear();
  recv_.clear();
  std::vector<Partner> to(R), from(R);
  owned_ids_.clear();
  for (std::size_t i = 0; i < held.size(); ++i) {
    destinations(held.x[i], held.y[i], d);
    const std::uint32_t id = held.id[i];
    if (d[0] == rank_) {
      owned_ids_.push_back(id);
      for (std::size_t k = 1; k < d.size(); ++k) to[static_cast<std::size_t>(d[k])].ids.push_back(id);
    } else {
      from[static_cast<std::size_t>(d[0])].ids.push_back(id);
    }
  }
  for (std::size_t r = 0; r < R; ++r) {
    for (auto* side : {&to, &from}) {
      Partner& p = (*side)[r];
      if (p.ids.empty()) continue;
      p.rank = static_cast<int>(r);
      std::sort(p.ids.begin(), p.ids.end());
      (side == &to ? send_ : recv_).push_back(std::move(p));
    }
  }
  std::sort(owned_ids_.begin(), owned_ids_.end());
  // Reference positions of this rank's grains for the migration test (id order; per slot in map_slots()).
  const auto order = id_index(held);
  local_ids_.resize(order.size());
  xm_.resize(order.size());
  ym_.resize(order.size());
  zm_.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto [id, i] = order[k];
    local_ids_[k] = id;
    xm_[k] = held.x[i];
    ym_[k] = held.y[i];
    zm_[k] = held.z[i];
  }
}

void DistributedDem::finish_migration(bool fresh) {
  reorders_seen_ = ~std::uint64_t{0};
  map_slots();
  if (engine_ && opt_.ghost_pairs_left_out && !fresh) {
    std::vector<std::uint8_t> ghost(owned_mask_.size());
    for (std::size_t s = 0; s < ghost.size(); ++s) ghost[s] = owned_mask_[s] ? 0 : 1;
    engine_->set_ghost_grains(std::move(ghost));
  }
  held_cuts_ = cuts_;
  ++stats_.migrations;
  ++migrations_since_recut_;
  migrate_next_ = false;
  // A fresh start evaluated the ghosts' first forces from this rank's grains only: take their owners'.
  if (fresh) exchange_ghosts();
}

void DistributedDem::migrate() {
  const double t0 = MPI_Wtime();
  const std::vector<double> work = owned_work();  // owned_slot_ order
  // The period that ends: none when the cuts move before any step (set_fixed_cuts right after the start).
  if (stats_.steps > steps_at_migration_) measure_imbalance(work);
  steps_at_migration_ = stats_.steps;
  if (!fixed_cuts() && opt_.recut_every > 0 &&
      migrations_since_recut_ >= static_cast<std::uint64_t>(opt_.recut_every)) {
    std::vector<double> xyw;
    xyw.reserve(4 * owned_slot_.size());
    if (engine_) {
      const dem::ParticleStore& p = engine_->particles();
      for (std::size_t k = 0; k < owned_slot_.size(); ++k) {
        const std::uint32_t s = owned_slot_[k];
        xyw.insert(xyw.end(), {p.x[s], p.y[s], static_cast<double>(p.id[s]), work[k]});
      }
    }
    recut(xyw);
  }
  if (opt_.migration_in_place) {
    migrate_in_place();
  } else {
    GrainSet& owned = owned_buffer_;
    owned_set(owned);
    distribute(owned, engine_ ? engine_->particles() : owned.grains, false);
  }
  stats_.migration_s += MPI_Wtime() - t0;
}

bool DistributedDem::map_slots() {
  if (!engine_) {
    owned_slot_.clear();
    return false;
  }
  const std::uint64_t reorders = engine_->stats().reorders;
  if (reorders == reorders_seen_) return false;
  const dem::ParticleStore& p = engine_->particles();
  const std::size_t n = p.size();
  const std::vector<std::uint32_t>& order = engine_->last_reorder();
  if (reorders_seen_ != ~std::uint64_t{0} && reorders == reorders_seen_ + 1 && order.size() == n &&
      owned_mask_.size() == n) {
    // One reorder since the maps were made: follow its permutation (slot k took old slot order[k]).
    std::vector<std::uint32_t> new_of_old(n);
    for (std::size_t k = 0; k < n; ++k) new_of_old[order[k]] = static_cast<std::uint32_t>(k);
    auto follow = [&](std::vector<std::uint32_t>& slots) {
      for (std::uint32_t& s : slots) s = new_of_old[s];
    };
    follow(owned_slot_);
    for (Partner& q : send_) follow(q.slots);
    for (Partner& q : recv_) follow(q.slots);
    auto permute = [&](auto& v) {
      auto old = v;
      for (std::size_t k = 0; k < n; ++k) v[k] = old[order[k]];
    };
    permute(xm_slot_);
    permute(ym_slot_);
    permute(zm_slot_);
    permute(owned_mask_);
    reorders_seen_ = reorders;
    return true;
  }
  // The slots in id order; every id list here is sorted, so each is matched by one walk along it.
  const auto idx = id_index(p);
  auto slots = [&](const std::vector<std::uint32_t>& ids, std::vector<std::uint32_t>& out) {
    out.resize(ids.size());
    std::size_t at = 0;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      while (at < idx.size() && idx[at].first < ids[k]) ++at;
      out[k] = at < idx.size() && idx[at].first == ids[k] ? idx[at].second : ~std::uint32_t{0};
    }
  };
  slots(owned_ids_, owned_slot_);
  for (Partner& q : send_) slots(q.ids, q.slots);
  for (Partner& q : recv_) slots(q.ids, q.slots);
  xm_slot_.resize(n);
  ym_slot_.resize(n);
  zm_slot_.resize(n);
  owned_mask_.assign(n, 0);
  std::size_t k = 0;
  for (const auto& [id, s] : idx) {
    while (k < local_ids_.size() && local_ids_[k] < id) ++k;
    xm_slot_[s] = xm_[k];
    ym_slot_[s] = ym_[k];
    zm_slot_[s] = zm_[k];
  }
  for (std::uint32_t s : owned_slot_) owned_mask_[s] = 1;
  reorders_seen_ = reorders;
  return true;
}

void DistributedDem::exchange_ghosts() {
  std::vector<MPI_Request> requests;
  requests.reserve(send_.size() + recv_.size());
  for (Partner& p : recv_) {
    p.buffer.resize(kGhostValues * p.ids.size());
    requests.emplace_back();
    MPI_Irecv(p.buffer.data(), static_cast<int>(p.buffer.size()), MPI_DOUBLE, p.rank, kGhostTag, comm_,
              &requests.back());
  }
  const dem::ParticleStore* src = engine_ ? &engine_->particles() : nullptr;
  for (Partner& p : send_) {
    p.buffer.clear();
    for (std::uint32_t s : p.slots)
      p.buffer.insert(p.buffer.end(), {src->x[s], src->y[s], src->z[s], src->vx[s], src->vy[s], src->vz[s],
                                       src->wx[s], src->wy[s], src->wz[s], src->fx[s], src->fy[s], src->fz[s],
                                       src->tx[s], src->ty[s], src->tz[s]});
    stats_.ghost_values_sent += p.buffer.size();
    requests.emplace_back();
    MPI_Isend(p.buffer.data(), static_cast<int>(p.buffer.size()), MPI_DOUBLE, p.rank, kGhostTag, comm_,
              &requests.back());
  }
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
  if (!engine_) return;
  dem::ParticleStore& p = engine_->particles();
  for (const Partner& q : recv_) {
    const double* v = q.buffer.data();
    for (std::uint32_t s : q.slots) {
      for (auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx,
                      &p.ty, &p.tz})
        (*a)[s] = *v++;
    }
  }
}

int DistributedDem::engine_threads() const {
  return cfg_.threads > 0 ? cfg_.threads : omp_get_max_threads();
}

std::array<double, 3> DistributedDem::motion_maxima() const {
  std::array<double, 3> m{0.0, 0.0, 0.0};
  if (!engine_) return m;
  const dem::ParticleStore& p = engine_->particles();
  const std::size_t n = p.size();
  const bool periodic = cfg_.tank.periodic_y;
  const double period = cfg_.tank.width;
  const double *x = p.x.data(), *y = p.y.data(), *z = p.z.data(), *vx = p.vx.data(), *vy = p.vy.data(),
               *vz = p.vz.data(), *fx = p.fx.data(), *fy = p.fy.data(), *fz = p.fz.data(),
               *im = p.inv_mass.data(), *x0 = xm_slot_.data(), *y0 = ym_slot_.data(), *z0 = zm_slot_.data();
  const std::uint8_t* owned = owned_mask_.data();
  double d2 = 0.0, v2 = 0.0, a2 = 0.0;
#pragma omp parallel for simd schedule(static) reduction(max : d2, v2, a2) num_threads(engine_threads())
  for (std::size_t s = 0; s < n; ++s) {
    const double dx = x[s] - x0[s], dz = z[s] - z0[s];
    const double dy = periodic ? dem::minimum_image(y[s] - y0[s], period) : y[s] - y0[s];
    const double w = owned[s] ? 1.0 : 0.0;  // the ghosts' velocities and forces are not their owners' yet
    d2 = std::max(d2, w * (dx * dx + dy * dy + dz * dz));
    v2 = std::max(v2, w * (vx[s] * vx[s] + vy[s] * vy[s] + vz[s] * vz[s]));
    a2 = std::max(a2, w * (fx[s] * fx[s] + fy[s] * fy[s] + fz[s] * fz[s]) * im[s] * im[s]);
  }
  return {d2, v2, a2};
}

void DistributedDem::run(std::uint64_t steps) {
  for (std::uint64_t s = 0; s < steps; ++s) {
    if (migrate_next_) migrate();
    bool lost = false;
    dem::LostParticleEvent event;
    if (engine_) {
      const double c0 = MPI_Wtime();
      struct AddTime {  // also when the step throws
        double& to;
        double from;
        ~AddTime() { to += MPI_Wtime() - from; }
      } add{stats_.compute_s, c0};
      try {
        engine_->step();
      } catch (const dem::ParticleLostError& e) {
        lost = true;
        event = e.event();
      }
    }
    time_ += cfg_.dt;
    ++stats_.steps;
    if (!lost) {
      // The slot maps follow the list build's reorder after a migration: the migration's work, timed as such.
      const double m0 = MPI_Wtime();
      if (map_slots()) stats_.migration_s += MPI_Wtime() - m0;
    }
    // One reduction: the lost-grain flag and the maxima over all owned grains of the squared displacement
    // since the last migration, speed and acceleration (the same values on any rank count).
    const double t0 = MPI_Wtime();
    const std::array<double, 3> m = lost ? std::array<double, 3>{0.0, 0.0, 0.0} : motion_maxima();
    double flags[4] = {lost ? 1.0 : 0.0, m[0], m[1], m[2]};
    MPI_Allreduce(MPI_IN_PLACE, flags, 4, MPI_DOUBLE, MPI_MAX, comm_);
    if (flags[0] > 0.0) {
      // The lowest rank that lost a grain names it on every rank.
      int who = lost ? rank_ : size_;
      MPI_Allreduce(MPI_IN_PLACE, &who, 1, MPI_INT, MPI_MIN, comm_);
      double v[5] = {static_cast<double>(event.id), event.position.x, event.position.y, event.position.z,
                     event.time};
      MPI_Bcast(v, 5, MPI_DOUBLE, who, comm_);
      int length = static_cast<int>(event.cause.size());
      MPI_Bcast(&length, 1, MPI_INT, who, comm_);
      event.cause.resize(static_cast<std::size_t>(length));
      MPI_Bcast(event.cause.data(), length, MPI_CHAR, who, comm_);
      event.id = static_cast<std::uint32_t>(v[0]);
      event.position = {v[1], v[2], v[3]};
      event.time = v[4];
      throw dem::ParticleLostError(event);
    }
    exchange_ghosts();
    stats_.exchange_s += MPI_Wtime() - t0;
    // An upper bound of any grain's displacement after the next drift, dt |v + dt F / (2 m)| more:
    // max |d| + dt max |v| + dt^2 max |F| / m.
    const double dt = cfg_.dt;
    const double bound = std::sqrt(flags[1]) + dt * std::sqrt(flags[2]) + dt * dt * std::sqrt(flags[3]);
    migrate_next_ = bound >= 0.5 * cfg_.skin;
  }
}

dem::ParticleStore DistributedDem::gather_grains() const {
  dem::ParticleStore out;
  gather_grains(out);
  return out;
}

void DistributedDem::gather_grains(dem::ParticleStore& out) const {
  std::vector<double>& mine = send_buffer_;
  mine.clear();
  const std::size_t record = grain_record_size(held_, 0);  // no wall slots in these records
  mine.reserve(owned_slot_.size() * record);
  if (engine_)
    for (std::uint32_t s : owned_slot_) append_grain(engine_->particles(), s, nullptr, 0, mine);
  Layout l;
  gather_on_root(comm_, rank_, size_, mine, l, recv_buffer_);
  GrainSet set;
  set.grains = std::move(out);
  clear_grains(set);
  if (held_ && !set.grains.held_force_enabled()) set.grains.enable_held_force();
  if (rank_ != 0) {
    out = std::move(set.grains);
    return;
  }
  // Grains numbered 0 .. N - 1 (every packing's) go straight to their slots in id order.
  const std::size_t n = static_cast<std::size_t>(l.total) / record;
  if (read_grains_at_their_ids(recv_buffer_.data(), n, held_, set.grains)) {
    out = std::move(set.grains);
    return;
  }
  clear_grains(set);
  reserve_grains(set, n);
  const double* const end = recv_buffer_.data() + l.total;
  for (const double* in = recv_buffer_.data(); in < end;) in = read_grain(in, set);
  std::vector<std::uint32_t> order(set.grains.size());
  std::iota(order.begin(), order.end(), 0U);
  std::sort(order.begin(), order.end(),
            [&](std::uint32_t a, std::uint32_t b) { return set.grains.id[a] < set.grains.id[b]; });
  set.grains.permute(order);
  out = std::move(set.grains);
}

dem::EngineState DistributedDem::gather_state() const {
  GrainSet& owned = owned_buffer_;
  owned_set(owned);
  std::vector<double>& mine = send_buffer_;
  mine.clear();
  append_grain_block(owned, mine);
  Layout l;
  gather_on_root(comm_, rank_, size_, mine, l, recv_buffer_);
  if (rank_ != 0) return {};
  GrainSet set;
  set.wall_slots = wall_slots_;
  if (held_) set.grains.enable_held_force();
  // At most this many grains (a record holds at least grain_record_size(held_, 0) values); reserving
  // address space touches no memory.
  reserve_grains(set, static_cast<std::size_t>(l.total) / grain_record_size(held_, 0));
  for (int r = 0; r < size_; ++r)
    read_grain_block(recv_buffer_.data() + l.displs[static_cast<std::size_t>(r)], set);
  dem::EngineState clock;
  clock.gate = gate_;
  clock.time = time_;
  clock.dt = cfg_.dt;
  if (engine_) clock.stats = engine_->stats();
  return engine_state_of(set, clock);
}

double DistributedDem::kinetic_energy() const {
  double e = 0.0;
  if (engine_) {
    const dem::ParticleStore& p = engine_->particles();
    for (std::uint32_t s : owned_slot_) {
      const double v2 = p.vx[s] * p.vx[s] + p.vy[s] * p.vy[s] + p.vz[s] * p.vz[s];
      const double w2 = p.wx[s] * p.wx[s] + p.wy[s] * p.wy[s] + p.wz[s] * p.wz[s];
      e += 0.5 * p.mass[s] * v2 + 0.5 * w2 / p.inv_inertia[s];
    }
  }
  return rank_ordered_sum(comm_, e);
}

double DistributedDem::max_speed() const {
  double m = 0.0;
  if (engine_) {
    const dem::ParticleStore& p = engine_->particles();
    for (std::uint32_t s : owned_slot_)
      m = std::max(m, p.vx[s] * p.vx[s] + p.vy[s] * p.vy[s] + p.vz[s] * p.vz[s]);
  }
  double all = 0.0;
  MPI_Allreduce(&m, &all, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return std::sqrt(all);
}

std::uint64_t DistributedDem::grains_faster_than(double speed) const {
  std::uint64_t n = 0;
  if (engine_) {
    const dem::ParticleStore& p = engine_->particles();
    const double s2 = speed * speed;
    for (std::uint32_t s : owned_slot_)
      n += p.vx[s] * p.vx[s] + p.vy[s] * p.vy[s] + p.vz[s] * p.vz[s] >= s2 ? 1 : 0;
  }
  std::uint64_t all = 0;
  MPI_Allreduce(&n, &all, 1, MPI_UINT64_T, MPI_SUM, comm_);
  return all;
}

void DistributedDem::set_materials(const dem::MaterialSet& mats) {
  mats_ = mats;
  if (engine_) engine_->set_materials(mats);
}

void DistributedDem::stop_grains() {
  if (!engine_) return;
  dem::ParticleStore& q = engine_->particles();
  for (auto* v : {&q.vx, &q.vy, &q.vz, &q.wx, &q.wy, &q.wz}) std::fill(v->begin(), v->end(), 0.0);
}

void DistributedDem::quench_grains() {
  if (engine_) dem::stop_grains_moving_against_their_force(engine_->particles());
}

dem::Vec3 DistributedDem::momentum() const {
  dem::Vec3 m{0.0, 0.0, 0.0};
  if (engine_) {
    const dem::ParticleStore& p = engine_->particles();
    for (std::uint32_t s : owned_slot_) {
      m.x += p.mass[s] * p.vx[s];
      m.y += p.mass[s] * p.vy[s];
      m.z += p.mass[s] * p.vz[s];
    }
  }
  return {rank_ordered_sum(comm_, m.x), rank_ordered_sum(comm_, m.y), rank_ordered_sum(comm_, m.z)};
}

}  // namespace grainflow::parallel
