#include "packing_progress.hpp"

#include <algorithm>
#include <cmath>

namespace grainflow::run {

void PackingProgressEstimate::update(const dem::PackingProgress& p, double wall_s) {
  // A new stage, or the same stage settled again from its start (the restore after every grain was
  // stopped): the decay so far is another settle's.
  if (p.stage != last_.stage || p.stage_steps < last_.stage_steps) history_.clear();
  last_ = p;
  history_.emplace_back(p.stage_steps, std::log(std::max(p.kinetic_ratio, 1e-300)));
  constexpr std::size_t window = 5;  // checks the decay rate is taken over
  while (history_.size() > window) history_.pop_front();
  const std::uint64_t floor_left = p.stage_min_steps > p.stage_steps ? p.stage_min_steps - p.stage_steps : 0;
  const std::uint64_t cap_left = p.stage_max_steps > p.stage_steps ? p.stage_max_steps - p.stage_steps : 0;
  known_ = false;
  if (p.kinetic_ratio < p.kinetic_tolerance) {
    // Below the threshold: the stage ends at its next check once its minimum is done (the restore stage also
    // waits for the fast grains, so at least one more check).
    const std::uint64_t one_check =
        history_.size() >= 2 ? p.stage_steps - history_[history_.size() - 2].first : 0;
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
  const bool restore = last_.stage == dem::PackingProgress::Stage::restore;
  return {{"stage", restore ? "restore" : "fill"},
          {"grains", last_.grains},
          {"steps", last_.steps},
          {"kinetic_ratio", last_.kinetic_ratio},
          {"kinetic_tolerance", last_.kinetic_tolerance},
          {"fast_grains", restore ? nlohmann::json(last_.fast_grains) : nlohmann::json()},
          {"fast_grains_allowed", restore ? nlohmann::json(last_.fast_grains_allowed) : nlohmann::json()},
          {"steps_left", known_ ? nlohmann::json(steps_left_) : nlohmann::json()}};
}

}  // namespace grainflow::run
