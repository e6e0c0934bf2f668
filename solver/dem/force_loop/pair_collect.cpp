#include "pair_collect.hpp"

#include <algorithm>

#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem::force_loop {

template <bool kPeriodic>
std::size_t collect_touching_pairs(PairBatch& b, const ForceLoopArrays& a, NeighborList& nl, double period,
                                   std::size_t i0, std::size_t row_end, bool prefetch_partners) {
  const double* const px = a.grains.x;
  const double* const py = a.grains.y;
  const double* const pz = a.grains.z;
  const double* const rad = a.grains.radius;
  const std::uint32_t* const off = nl.offsets_data();
  const std::uint32_t* const nbr = nl.neighbors_data();
  std::uint8_t* const tch = nl.touching_data();
  const ShearHistory* const shr = nl.shear_data();
  const std::size_t last_slot = nl.rows() - 1;  // a local copy: the prefetch would reload a shared count
  b.clear();
  std::uint32_t* bk = b.entry();
  std::uint32_t* bj = b.partner();
  std::uint32_t* bi = b.row();
  std::uint32_t* broken = b.broken();
  std::size_t m = 0;
  std::size_t nbroken = 0;
  std::size_t block_entries = 0;
  std::size_t i1 = i0;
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
      // The entries that came apart are listed without a branch and cleared after the loop: a branch on
      // `touch` would be mispredicted for a good share of the entries.
      const unsigned now = touch ? 1U : 0U;
      broken[nbroken] = k;
      nbroken += tch[k] & (now ^ 1U);
      tch[k] = static_cast<std::uint8_t>(now);
      // The history array streams through memory (24 B per entry): ask for it now, the gather reads it.
      __builtin_prefetch(shr + k);
      farthest = std::max(farthest, j);
      // Only the indices: the gather recomputes the separation of the touching pairs (the same operations,
      // so the same values) from arrays still in L1. Fewer live pointers here: no spills.
      bk[m] = k;
      bj[m] = j;
      bi[m] = static_cast<std::uint32_t>(i1);
      m += now;
    }
    if (prefetch_partners) {  // the same for the whole loop: predicted
      const std::size_t ahead = std::min<std::size_t>(farthest + kPrefetchAhead, last_slot);
      for (const double* p : {px, py, pz, rad, a.grains.vx, a.grains.vy, a.grains.vz, a.grains.wx,
                              a.grains.wy, a.grains.wz, a.grains.mass})
        __builtin_prefetch(p + ahead);
      for (const double* p : {a.sums.fx, a.sums.fy, a.sums.fz, a.sums.tx, a.sums.ty, a.sums.tz})
        __builtin_prefetch(p + ahead, 1);
    }
  }
  b.set_size(m);
  for (std::size_t q = 0; q < nbroken; ++q) nl.clear_history(broken[q]);
  return i1;
}

template std::size_t collect_touching_pairs<true>(PairBatch&, const ForceLoopArrays&, NeighborList&, double,
                                                  std::size_t, std::size_t, bool);
template std::size_t collect_touching_pairs<false>(PairBatch&, const ForceLoopArrays&, NeighborList&, double,
                                                   std::size_t, std::size_t, bool);

}  // namespace grainflow::dem::force_loop
