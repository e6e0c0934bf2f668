#include "packing_progress.hpp"

#include <algorithm>
#include <cmath>

namespace grainflow::run {

void PackingProgressEstimate::update(const dem::PackingProgress& p, double wall_s) {
  // A new stage, or the same stage settled again from its start (the restore after the quench): the decay so
  // far is another settle's.
  if (p.stage != last_.stage || p.stage_steps < last_.stage_steps) history_.clear();
  last_ = p;
  history_.emplace_back(p.stage_steps, std::log(std::max(p.kinetic_ratio, 1e-300)));
  constexpr std::size_t window = 5;  // checks the decay rate is taken over
  while (history_.size() > window) history_.pop_front();
  const std::uint64_t floor_left = p.stage_min_steps > p.stage_steps ? p.stage_min_steps - p.stage_steps : 0;
  const std::uint64_t cap_left = p.stage_max_steps > p.stage_steps ? p.stage_max_steps - p.stage_steps : 0;
  known_ = false;
  const std::uint64_t one_check = p.check_steps;
  const bool too_many_fast =
      p.stage != dem::PackingProgress::Stage::fill && p.fast_grains > p.fast_grains_allowed;
  if (p.stage == dem::PackingProgress::Stage::quench) {
    // The quench runs its fixed length; then the restore settles again, at least one check.
    steps_left_ = cap_left + one_check;
    known_ = true;
  } else if (p.stage == dem::PackingProgress::Stage::restore && p.kinetic_ratio < p.kinetic_tolerance &&
             too_many_fast) {
    // The energy is low but too many grains are fast: a bed that rings (docs/dem.md "Packing") rarely settles
    // by itself, so the bound: the restore's max, the quench and one check of the settle after it.
    steps_left_ = cap_left + p.quench_steps + one_check;
    known_ = true;
  } else if (p.kinetic_ratio < p.kinetic_tolerance) {
    // Below the threshold: the stage ends at its next check once its minimum is done.
    steps_left_ = std::max(floor_left, one_check);
    known_ = true;
  } else if (history_.size() >= 2) {
    const auto& [s0, l0] = history_.front();
    const auto& [s1, l1] = history_.back();
    const double rate = (l0 - l1) / static_cast<double>(s1 - s0);  // d(-ln KE)/d step
    if (rate > 0.0) {
      const double left = (l1 - std::log(p.kinetic_tolerance)) / rate;
      steps_left_ = std::min(cap_left, std::max(floor_left, static_cast<std::uint64_t>(std::ceil(left))));
      known_ = true;
    }
  }
  if (!known_) {  // the fraction stays where it was: a progress bar does not run backwards
    eta_s_ = 0.0;
    return;
  }
  const double done = static_cast<double>(p.steps), left = static_cast<double>(steps_left_);
  fraction_ = std::max(fraction_, done + left > 0.0 ? done / (done + left) : 0.0);
  const double done_here = done - static_cast<double>(steps0_);
  eta_s_ = done_here > 0.0 ? wall_s / done_here * left : 0.0;
}

nlohmann::json PackingProgressEstimate::to_json() const {
  const bool fill = last_.stage == dem::PackingProgress::Stage::fill;
  const bool restore = !fill;  // the fast grains are counted in the restore and the quench
  const char* stage = fill                                                 ? "fill"
                      : last_.stage == dem::PackingProgress::Stage::quench ? "quench"
                                                                           : "restore";
  return {{"stage", stage},
          {"grains", last_.grains},
          {"steps", last_.steps},
          {"kinetic_ratio", last_.kinetic_ratio},
          {"kinetic_tolerance", last_.kinetic_tolerance},
          {"fast_grains", restore ? nlohmann::json(last_.fast_grains) : nlohmann::json()},
          {"fast_grains_allowed", restore ? nlohmann::json(last_.fast_grains_allowed) : nlohmann::json()},
          {"steps_left", known_ ? nlohmann::json(steps_left_) : nlohmann::json()}};
}

}  // namespace grainflow::run
