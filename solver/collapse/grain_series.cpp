#include "grainflow/solver/collapse/grain_series.hpp"

#include "grainflow/solver/collapse/rest_criterion.hpp"

namespace grainflow::collapse {

GrainSeries measure_grains(const GrainState& grains, const ProfileSettings& settings,
                           const GrainReduction& reduction) {
  GrainSeries m;
  m.profile = surface_profile(grains, settings, reduction);
  m.collapse = measure_collapse(grains, settings, m.profile, reduction);
  m.deposit = deposit_front(grains, settings, reduction);
  m.bulk_speed = bulk_speed(grains, reduction);
  return m;
}

}  // namespace grainflow::collapse
