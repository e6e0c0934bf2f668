#include "grainflow/solver/dem/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <omp.h>

namespace grainflow::dem {

CellGrid::CellGrid(const TankConfig& tank, double cutoff) {
  if (!(cutoff > 0.0)) throw std::invalid_argument("CellGrid: cutoff must be > 0");
  auto count = [cutoff](double extent) { return std::max(1, static_cast<int>(std::floor(extent / cutoff))); };
  nx_ = count(tank.length);
  ny_ = count(tank.width);
  nz_ = count(tank.height);
  // Guard against huge grids (e.g. a tall, empty domain): cap the cell count, enlarging cells.
  while (static_cast<double>(nx_) * ny_ * nz_ > 6.4e7) {
    nx_ = std::max(1, nx_ / 2);
    nz_ = std::max(1, nz_ / 2);
  }
  hx_ = tank.length / nx_;
  hy_ = tank.width / ny_;
  hz_ = tank.height / nz_;
  periodic_y_ = tank.periodic_y;
  period_y_ = tank.width;
}

std::uint32_t CellGrid::cell_of(double x, double y, double z) const {
  const int ix = std::clamp(static_cast<int>(std::floor(x / hx_)), 0, nx_ - 1);
  const int iy = std::clamp(static_cast<int>(std::floor(y / hy_)), 0, ny_ - 1);
  const int iz = std::clamp(static_cast<int>(std::floor(z / hz_)), 0, nz_ - 1);
  // x-major: the cells of one x slice (all y, z) are consecutive, so that a pair's two slots are at most
  // about one slice of grains apart in the sorted order (NeighborList::chunk_rows()).
  return static_cast<std::uint32_t>((ix * nz_ + iz) * ny_ + iy);
}

std::vector<std::uint32_t> CellGrid::sorted_order(const ParticleStore& p, bool ids_within_cells) const {
  const std::size_t n = p.size();
  std::vector<std::uint32_t> cell(n);
  std::vector<std::uint32_t> start(cells() + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = cell_of(p.x[i], p.y[i], p.z[i]);
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < cells(); ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[start[cell[i]]++] = static_cast<std::uint32_t>(i);
  if (ids_within_cells) {
    // start[c] is now the end of cell c's slots; a cell holds a few grains, so an insertion sort.
    const std::uint32_t* id = p.id.data();
    std::uint32_t first = 0;
    for (std::size_t c = 0; c < cells(); ++c) {
      const std::uint32_t last = start[c];
      for (std::uint32_t k = first + 1; k < last; ++k) {
        const std::uint32_t s = order[k];
        std::uint32_t m = k;
        for (; m > first && id[order[m - 1]] > id[s]; --m) order[m] = order[m - 1];
        order[m] = s;
      }
      first = last;
    }
  }
  return order;
}

std::size_t NeighborList::bytes() const {
  return offsets_.capacity() * sizeof(std::uint32_t) + j_.capacity() * sizeof(std::uint32_t) +
         shear_.capacity() * sizeof(ShearHistory) + roll_.capacity() * sizeof(RollHistory) +
         id_.capacity() * sizeof(std::uint32_t) + touch_.capacity() +
         (carry_offsets_.capacity() + carry_partner_.capacity() + cell_.capacity() + cell_start_.capacity() +
          cell_items_.capacity() + fill_.capacity() + counts_.capacity()) *
             sizeof(std::uint32_t) +
         carry_shear_.capacity() * sizeof(ShearHistory) + carry_roll_.capacity() * sizeof(RollHistory) +
         [this] {
           std::size_t b = 0;
           for (const auto& v : buf_) b += v.capacity() * sizeof(std::uint32_t);
           return b;
         }();
}

void NeighborList::enable_rolling_history() {
  if (rolling_) return;
  rolling_ = true;
  roll_.assign(j_.size(), RollHistory{});
}

namespace {
// Makes room for n elements in an array whose contents are no longer needed: a growing std::vector would
// hold its old and its new block at once (the transient peak of a rebuild), so the old block is released
// first; 1/8 headroom lets the next builds, whose entry count varies slightly, reuse the block.
template <class T>
void make_room(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  std::vector<T>().swap(v);
  v.reserve(n + n / 8);
}
}  // namespace

// A rebuild in five phases (each below): carry the non-empty histories out, bin the grains into cells, find
// each row's partners, lay the rows out as the new list, carry the histories back in.
void NeighborList::build(const ParticleStore& p, const TankConfig& tank, const CellGrid& grid, double skin,
                         int threads, const std::vector<std::uint32_t>& old_slot_of_new,
                         const std::uint8_t* ghost) {
  const std::size_t n = p.size();
  const int nt = std::max(1, threads);
  const bool have_old = !offsets_.empty() && rows() == n;
  if (have_old) carry_out_histories(n, nt);
  bin_into_cells(p, grid);
  find_row_partners(p, tank, grid, skin, nt, ghost);
  lay_out_rows(n, nt);
  if (have_old) carry_in_histories(p, nt, old_slot_of_new);
  id_ = p.id;
  update_chunking(grid, p.x);
}

// Carry-over, step 1: copy the non-empty histories of the old list (the touching pairs, about half of the
// entries in a dense packing) with their partner's permanent id into compact arrays, row by old row; the
// new list then overwrites the old one in place. A rebuild holds one full list plus the compact copy, not
// two full lists. Old row oi owns carry entries [carry_offsets_[oi], carry_offsets_[oi + 1]).
void NeighborList::carry_out_histories(std::size_t n, int nt) {
  carry_offsets_.assign(n + 1, 0);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::size_t oi = 0; oi < n; ++oi) {
    std::uint32_t c = 0;
    for (std::uint32_t ok = offsets_[oi]; ok < offsets_[oi + 1]; ++ok) c += history_empty(ok) ? 0 : 1;
    carry_offsets_[oi + 1] = c;
  }
  for (std::size_t oi = 0; oi < n; ++oi) carry_offsets_[oi + 1] += carry_offsets_[oi];
  carry_partner_.resize(carry_offsets_[n]);
  carry_shear_.resize(carry_offsets_[n]);
  if (rolling_) carry_roll_.resize(carry_offsets_[n]);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::size_t oi = 0; oi < n; ++oi) {
    std::uint32_t c = carry_offsets_[oi];
    for (std::uint32_t ok = offsets_[oi]; ok < offsets_[oi + 1]; ++ok) {
      if (history_empty(ok)) continue;
      carry_partner_[c] = id_[j_[ok]];
      carry_shear_[c] = shear_[ok];
      if (rolling_) carry_roll_[c] = roll_[ok];
      ++c;
    }
  }
}

// The grains binned into cells: cell_start_ / cell_items_ (counting sort, deterministic).
void NeighborList::bin_into_cells(const ParticleStore& p, const CellGrid& grid) {
  const std::size_t n = p.size();
  cell_.resize(n);
  cell_start_.assign(grid.cells() + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_[i] = grid.cell_of(p.x[i], p.y[i], p.z[i]);
    ++cell_start_[cell_[i] + 1];
  }
  for (std::size_t c = 0; c < grid.cells(); ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items_[fill_[cell_[i]]++] = static_cast<std::uint32_t>(i);
}

// Row i's partners j > i within r_i + r_j + skin, from the 27 (or fewer) cells around i's, appended to `out`
// in cell order; none that is flagged in `ghost` when i is.
void NeighborList::append_row_partners(const ParticleStore& p, const TankConfig& tank, const CellGrid& grid,
                                       double skin, std::size_t i, const std::uint8_t* ghost,
                                       std::vector<std::uint32_t>& out) const {
  const int nx = grid.nx_, ny = grid.ny_, nz = grid.nz_;
  const bool periodic = tank.periodic_y;
  const double period = tank.width;
  // Distinct y-neighbour offsets (fewer than 3 cells in a periodic y would visit a cell twice).
  static constexpr int kAround[3] = {-1, 0, 1};
  static constexpr int kAll[2] = {0, 1};
  const int* dys = periodic && ny < 3 ? kAll : kAround;
  const int ndy = periodic && ny < 3 ? ny : 3;
  const std::uint32_t c = cell_[i];
  const int iy = static_cast<int>(c % static_cast<std::uint32_t>(ny));
  const int iz = static_cast<int>((c / static_cast<std::uint32_t>(ny)) % static_cast<std::uint32_t>(nz));
  const int ix = static_cast<int>(c / static_cast<std::uint32_t>(ny * nz));
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i];
  const std::uint8_t* skip = ghost && ghost[i] ? ghost : nullptr;
  for (int dz = -1; dz <= 1; ++dz) {
    const int jz = iz + dz;
    if (jz < 0 || jz >= nz) continue;
    for (int d = 0; d < ndy; ++d) {
      int jy = iy + dys[d];
      if (periodic) {
        jy = ((jy % ny) + ny) % ny;
      } else if (jy < 0 || jy >= ny) {
        continue;
      }
      for (int dx = -1; dx <= 1; ++dx) {
        const int jx = ix + dx;
        if (jx < 0 || jx >= nx) continue;
        const std::size_t cc = (static_cast<std::size_t>(jx) * nz + jz) * ny + jy;
        for (std::uint32_t k = cell_start_[cc]; k < cell_start_[cc + 1]; ++k) {
          const std::uint32_t j = cell_items_[k];
          if (j <= i) continue;  // half list: the pair belongs to its lower slot's row
          if (skip && skip[j]) continue;
          const double ddx = xi - p.x[j];
          double ddy = yi - p.y[j];
          if (periodic) ddy = minimum_image(ddy, period);
          const double ddz = zi - p.z[j];
          const double cut = ri + p.radius[j] + skin;
          if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) out.push_back(j);
        }
      }
    }
  }
}

// Every row's partners: static contiguous ranges of rows per thread, each thread's buffer holding its rows
// in order; thread 0 writes straight into j_ (its old entries are no longer needed: the carried histories
// were copied out).
void NeighborList::find_row_partners(const ParticleStore& p, const TankConfig& tank, const CellGrid& grid,
                                     double skin, int nt, const std::uint8_t* ghost) {
  const std::size_t n = p.size();
  counts_.assign(n, 0);
  if (buf_.size() < static_cast<std::size_t>(nt)) buf_.resize(static_cast<std::size_t>(nt));
  const std::size_t old_entries = j_.size();
  j_.clear();
  make_room(j_, old_entries + old_entries / 16);  // thread 0's rows, pushed below
  for (auto& v : buf_) v.clear();                 // a team smaller than nt leaves some empty (never stale)
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
    const int tn = omp_get_num_threads();
    const std::size_t b = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(tn);
    const std::size_t e = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(tn);
    auto& out = t == 0 ? j_ : buf_[static_cast<std::size_t>(t)];
    out.clear();
    for (std::size_t i = b; i < e; ++i) {
      const std::size_t before = out.size();
      append_row_partners(p, tank, grid, skin, i, ghost, out);
      counts_[i] = static_cast<std::uint32_t>(out.size() - before);
    }
  }
}

// The rows as one list (thread 0's already in place at the front of j_), and empty histories and touching
// flags for every entry.
void NeighborList::lay_out_rows(std::size_t n, int nt) {
  offsets_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) offsets_[i + 1] = offsets_[i] + counts_[i];
  std::size_t pos = j_.size();
  j_.resize(offsets_[n]);
  for (std::size_t t = 1; t < static_cast<std::size_t>(nt); ++t) {
    const auto& v = buf_[t];
    std::copy(v.begin(), v.end(), j_.begin() + static_cast<std::ptrdiff_t>(pos));
    pos += v.size();
  }
  make_room(shear_, j_.size());
  shear_.assign(j_.size(), ShearHistory{});
  if (rolling_) {
    make_room(roll_, j_.size());
    roll_.assign(j_.size(), RollHistory{});
  }
  make_room(touch_, j_.size());
  touch_.assign(j_.size(), 0);
}

// Carry-over, step 2: row of new slot i was row old_slot_of_new[i]; match partners by permanent id. The
// half list keeps a pair in its lower slot's row: after a reorder the pair may have been kept by the other
// grain's old row, from whose side the springs are the negatives (the law is antisymmetric: en, vr and the
// relative rotation all change sign; test PairChangingRowsKeepsItsHistoryNegated). A carried history is
// non-empty, so its entry starts as touching (as the flag of a non-empty history).
void NeighborList::carry_in_histories(const ParticleStore& p, int nt,
                                      const std::vector<std::uint32_t>& old_slot_of_new) {
  const std::size_t n = p.size();
  const std::uint32_t* ids = p.id.data();
  auto old_row = [&](std::size_t slot) { return old_slot_of_new.empty() ? slot : old_slot_of_new[slot]; };
  // The carried entry of old row `row` whose partner is `partner`, or -1.
  auto carried = [&](std::size_t row, std::uint32_t partner) -> std::int64_t {
    for (std::uint32_t c = carry_offsets_[row]; c < carry_offsets_[row + 1]; ++c)
      if (carry_partner_[c] == partner) return c;
    return -1;
  };
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      const std::uint32_t j = j_[k];
      double sign = 1.0;
      std::int64_t c = carried(old_row(i), ids[j]);
      if (c < 0) {
        c = carried(old_row(j), ids[i]);
        sign = -1.0;
      }
      // Not carried: a pair not in the old list was at least skin apart minus motion, not touching.
      if (c < 0) continue;
      const auto cu = static_cast<std::size_t>(c);
      for (std::size_t d = 0; d < ShearHistory::kSize; ++d)
        shear_[k].shear[d] = sign * carry_shear_[cu].shear[d];
      if (rolling_)
        for (std::size_t d = 0; d < RollHistory::kSize; ++d)
          roll_[k].roll[d] = sign * carry_roll_[cu].roll[d];
      touch_[k] = 1;
    }
  }
}

void NeighborList::update_chunking(const CellGrid& grid, const std::vector<double>& x_at_build) {
  // The force loop (force_schedule.cpp) writes a pair's reaction into the partner's row; with every partner
  // in the row's chunk or the next, a chunk writes only into itself and the next one, so the even chunks run
  // in parallel, then the odd ones. The cut depends on the list (and on the slice positions of its rows)
  // only, never on the thread count: the forces are the same sums in the same order for any number of
  // threads.
  const std::size_t n = rows();
  std::uint32_t span = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k)
      span = std::max(span, static_cast<std::uint32_t>(j_[k] - i));
  constexpr std::uint32_t kMinChunk = 256;  // amortises the per-chunk scheduling; any value is exact
  chunk_ = std::max<std::uint32_t>(kMinChunk, span + 1);
  chunk_begin_.assign(1, 0);
  slices_used_ = false;
  if (slice_chunks_ && n > 0 && x_at_build.size() == n) {
    // Cell order (x-major) puts the rows of slice s before those of s + 1; a partner of row i lies in the
    // cells around i's with a later slot, so in i's slice or the next: slices are valid chunks.
    bool ordered = true;
    int prev = grid.slice_of(x_at_build[0]);
    for (std::size_t i = 1; i < n && ordered; ++i) {
      const int s = grid.slice_of(x_at_build[i]);
      ordered = s >= prev;
      prev = s;
    }
    if (ordered) {
      const int s0 = grid.slice_of(x_at_build[0]) / 2 * 2;  // even, so that local and global parity agree
      const int s1 = grid.slice_of(x_at_build[n - 1]);
      chunk_begin_.assign(static_cast<std::size_t>(s1 - s0) + 2, static_cast<std::uint32_t>(n));
      chunk_begin_[0] = 0;
      std::size_t i = 0;
      for (int s = s0 + 1; s <= s1; ++s) {
        while (i < n && grid.slice_of(x_at_build[i]) < s) ++i;
        chunk_begin_[static_cast<std::size_t>(s - s0)] = static_cast<std::uint32_t>(i);
      }
      slices_used_ = true;
      return;
    }
  }
  for (std::size_t r = chunk_; r < n; r += chunk_) chunk_begin_.push_back(static_cast<std::uint32_t>(r));
  if (n > 0) chunk_begin_.push_back(static_cast<std::uint32_t>(n));
}

}  // namespace grainflow::dem
