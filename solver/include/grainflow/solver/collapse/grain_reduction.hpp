#pragma once
// How the measures of the grains combine what each part of the grains gives (collapse/grain_series.hpp).
//
// A measure is computed over the grains it is given, then reduced: on one process those are all the grains
// and the reduction leaves the values as they are (whole_grains()); on MPI ranks each rank gives its owned
// grains and the reduction combines the ranks' values (parallel/rank_grain_reduction.hpp), so that no grain
// has to move. Every part calls the same reductions in the same order with arrays of the same length, and
// every part gets the combined values. Maxima are the same whatever the split; sums are ExactSum
// (collapse/exact_sum.hpp), the same bits whatever the split: so the measures of a run on ranks are
// bitwise those of the same grains on one process.
#include <span>

#include "grainflow/solver/collapse/exact_sum.hpp"

namespace grainflow::collapse {

class GrainReduction {
 public:
  virtual ~GrainReduction() = default;
  // Each element becomes its maximum over all parts.
  virtual void max(std::span<double> values) const = 0;
  // Each element becomes the combination (collapse::combine) of all parts' elements.
  virtual void sum(std::span<ExactSum> values) const = 0;
};

// The grains are all here: the values stay as they are.
const GrainReduction& whole_grains();

}  // namespace grainflow::collapse
