#pragma once
// All the measures of the grains that a collapse's series row takes (solver/run/collapse_case.cpp): the
// surface profile, the collapse measures, the deposit fronts and the bulk speed.
//
// On MPI ranks every rank calls this with its owned grains and a reduction over the ranks
// (parallel/rank_grain_reduction.hpp); every rank gets the measures of all grains, bitwise those of one
// process holding them all (exact sums, collapse/exact_sum.hpp), and no grain moves for them.
#include "grainflow/solver/collapse/diagnostics.hpp"
#include "grainflow/solver/collapse/front.hpp"
#include "grainflow/solver/collapse/grain_reduction.hpp"

namespace grainflow::collapse {

struct GrainSeries {
  SurfaceProfile profile;
  CollapseMeasures collapse;
  DepositFront deposit;
  double bulk_speed = 0.0;  // m/s
};

GrainSeries measure_grains(const GrainState& grains, const ProfileSettings& settings,
                           const GrainReduction& reduction = whole_grains());

}  // namespace grainflow::collapse
