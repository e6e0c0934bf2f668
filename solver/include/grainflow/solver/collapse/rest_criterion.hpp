#pragma once
// When a collapse has stopped: a rest criterion that tolerates the elastic vibration of soft grains.
//
// The kinetic-energy test (E_k < 1e-6 M g h0) is never met by softened grains, which keep vibrating at
// mm/s in a deposit that no longer changes. This criterion asks instead that the deposit's shape holds
// still and that the bulk of the grains is slow:
//   over a window of at least window_T (in T = t / sqrt(h0/g)), the connected-deposit front
//   (collapse/front.hpp) stays within front_tolerance (one profile bin, ~2 d), the maximum height within
//   height_tolerance (one grain diameter d), and at every sample of the window the mass-weighted mean grain
//   speed stays below speed_threshold = rest_speed sqrt(g d).
// T_stop is the start of the earliest such window (its first sample). Detection is armed once the gate is
// clear and the bulk speed has exceeded the threshold (the grains have moved), so the column at rest before
// the release does not count. A sample that breaks the window moves its start on; a fast sample empties it.
//
// It is fed the series samples in time order (computed at series output times only), and is rebuilt
// exactly on resume by feeding it the rows written before the checkpoint.
#include <deque>
#include <string>

#include "grainflow/solver/collapse/diagnostics.hpp"

namespace grainflow::collapse {

struct RestSettings {
  double window_T = 1.0;
  double front_tolerance = 0.0;   // m
  double height_tolerance = 0.0;  // m
  double speed_threshold = 0.0;   // m/s
  double armed_after_T = 0.0;     // the gate is clear after this T
};

struct RestSample {
  double T = 0.0;
  double front = 0.0;       // connected-deposit front, m
  double height = 0.0;      // maximum height, m
  double bulk_speed = 0.0;  // mass-weighted mean grain speed, m/s
};

class RestDetector {
 public:
  explicit RestDetector(const RestSettings& settings) : settings_(settings) {}
  void add(const RestSample& sample);  // samples in increasing T
  bool armed() const { return armed_; }
  bool at_rest() const { return at_rest_; }
  // The start of the rest window that holds at the last sample; -1 when the grains are not at rest.
  double T_stop() const { return at_rest_ ? window_.front().T : -1.0; }
  // The first T_stop ever established (the one an early end stops at); -1 when never at rest.
  double first_T_stop() const { return first_T_stop_; }
  const RestSettings& settings() const { return settings_; }

 private:
  RestSettings settings_;
  bool armed_ = false, at_rest_ = false;
  double first_T_stop_ = -1.0;
  std::deque<RestSample> window_;
};

// Mass-weighted mean speed sum m |v| / sum m of the grains, m/s (0 for none); `reduction` as in
// diagnostics.hpp (exact sums, the same bits for any split of the grains).
double bulk_speed(const GrainState& grains, const GrainReduction& reduction = whole_grains());

}  // namespace grainflow::collapse
