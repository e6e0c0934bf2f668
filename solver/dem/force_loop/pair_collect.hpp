#pragma once
// Pass 1a of the force loop: the distance test on the neighbour-list entries of a block of rows.
#include <cstddef>
#include <cstdint>

#include "force_arrays.hpp"
#include "grainflow/solver/dem/neighbor_list.hpp"
#include "grainflow/solver/dem/pair_batch.hpp"

namespace grainflow::dem::force_loop {

// Rows' partners lie up to K = chunk_rows() slots away. Where that window is wide (K >= kPrefetchWindow:
// slabs a few times the reference width, 100k-1M grains) each row prefetches the grain arrays just past its
// farthest partner (docs/dem.md, "Force loop"); in a narrow slab the window stays in cache and the
// prefetches only cost issue slots, so they are off.
constexpr std::uint32_t kPrefetchWindow = 1024;
constexpr std::uint32_t kPrefetchAhead = 16;  // slots past the farthest partner (two lines of doubles)

// From row i0 on, up to row_end, as many rows as the batch holds (cut by list entries, not pairs; a row
// longer than the batch grows it): every entry's |x_i - x_j|^2 (minimum image over `period` when
// kPeriodic) against (r_i + r_j)^2; the touching pairs' entry, partner and row appended to the batch
// without a branch; the touching byte of every entry updated, and the history of each entry whose pair came
// apart cleared (LIGGGHTS surfacesClose). Returns the end of the block's rows.
template <bool kPeriodic>
std::size_t collect_touching_pairs(PairBatch& b, const ForceLoopArrays& a, NeighborList& nl, double period,
                                   std::size_t i0, std::size_t row_end, bool prefetch_partners);

}  // namespace grainflow::dem::force_loop
