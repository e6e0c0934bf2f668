#pragma once
// Pass 3 of the force loop: a block's results back into the histories and the grains' sums.
#include <cstddef>

#include "force_arrays.hpp"
#include "grainflow/solver/dem/contact_history.hpp"
#include "grainflow/solver/dem/pair_batch.hpp"

namespace grainflow::dem::force_loop {

// For the block of rows [i0, i1) whose pairs the law has evaluated (the batch's row sums are the scratch):
// the updated histories written back (the rolling ones with kRolling), the largest overlap ratio folded into
// max_ratio, the reactions added to the partners (-F; torque -crj (en x Ft) + M_r) and each row's own pairs
// summed from zero in list order and added to its grain. Flat loops over the pairs: the same additions in
// the same order as a row-by-row loop that evaluates each pair where it finds it (docs/dem.md,
// "Determinism").
template <bool kRolling>
void scatter_pair_forces(PairBatch& b, ShearHistory* shear, RollHistory* roll, const GrainSums& sums,
                         std::size_t i0, std::size_t i1, double& max_ratio);

}  // namespace grainflow::dem::force_loop
