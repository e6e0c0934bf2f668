#pragma once
// The packing's progress for the run's reports: the settling kinetic energy of the fill decays about
// exponentially once the grains have landed, so the steps left to its stop threshold are extrapolated from
// the decay rate of ln(KE) over the last checks, and the steps never fall short of the fill's free-fall time.
#include <cstdint>
#include <deque>

#include <nlohmann/json.hpp>

#include "grainflow/solver/dem/packing.hpp"

namespace grainflow::run {

class PackingProgressEstimate {
 public:
  // `wall_s`: the wall time of this process's part of the packing, whose steps start at the steps set by
  // resumed_at() (a packing continued from its checkpoint; 0 by default).
  void update(const dem::PackingProgress& p, double wall_s);
  void resumed_at(std::uint64_t steps) { steps0_ = steps; }
  // Fraction of the packing's estimated steps done, 0..1: 0 until the decay rate is first known, then the
  // largest estimate so far (it holds while the energy rises again, as when a new layer of grains lands).
  double fraction() const { return fraction_; }
  // Wall time left (s): 0 when unknown (the kinetic energy not decaying yet).
  double eta_s() const { return eta_s_; }
  // {"stage", "grains", "steps", "kinetic_ratio", "kinetic_tolerance", "fast_grains", "fast_grains_allowed",
  // "steps_left"} (the fast grains null in the fill, steps_left null when unknown), the packing part of a
  // progress report.
  nlohmann::json to_json() const;

 private:
  dem::PackingProgress last_;
  std::deque<std::pair<std::uint64_t, double>> history_;  // (stage steps, ln KE) of the last checks
  double fraction_ = 0.0, eta_s_ = 0.0;
  bool known_ = false;
  std::uint64_t steps_left_ = 0;
  std::uint64_t steps0_ = 0;
};

}  // namespace grainflow::run
