#include "grainflow/solver/collapse/rest_criterion.hpp"

#include <algorithm>
#include <cmath>

namespace grainflow::collapse {

void RestDetector::add(const RestSample& s) {
  if (!armed_) {
    if (s.T <= settings_.armed_after_T || !(s.bulk_speed > settings_.speed_threshold)) return;
    armed_ = true;
  }
  if (!(s.bulk_speed < settings_.speed_threshold)) {  // moving (or NaN): no rest window runs through it
    window_.clear();
    at_rest_ = false;
    return;
  }
  window_.push_back(s);
  // Drop the oldest samples until the window's front and height ranges are within the tolerances.
  for (;;) {
    double f_lo = window_.front().front, f_hi = f_lo, h_lo = window_.front().height, h_hi = h_lo;
    for (const auto& w : window_) {
      f_lo = std::min(f_lo, w.front), f_hi = std::max(f_hi, w.front);
      h_lo = std::min(h_lo, w.height), h_hi = std::max(h_hi, w.height);
    }
    if (f_hi - f_lo <= settings_.front_tolerance && h_hi - h_lo <= settings_.height_tolerance) break;
    window_.pop_front();
  }
  // 1e-9: T of the samples is t / sqrt(h0/g) on step boundaries; a window of exactly window_T counts.
  at_rest_ = window_.back().T - window_.front().T >= settings_.window_T - 1e-9;
  if (at_rest_ && first_T_stop_ < 0.0) first_T_stop_ = window_.front().T;
}

double bulk_speed(const GrainState& g, const GrainReduction& reduction) {
  // The scales of the sums: the largest momentum m |v| and the largest mass, over all parts.
  double maxima[2] = {0.0, 0.0};
  auto speed = [&](std::size_t p) {
    return std::sqrt(g.vx[p] * g.vx[p] + g.vy[p] * g.vy[p] + g.vz[p] * g.vz[p]);
  };
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    maxima[0] = std::max(maxima[0], g.mass[p] * speed(p));
    maxima[1] = std::max(maxima[1], g.mass[p]);
  }
  reduction.max(maxima);
  const ExactScale momentum_scale(maxima[0]), mass_scale(maxima[1]);
  ExactSum sums[2];  // momentum, mass
  for (std::size_t p = 0; p < g.x.size(); ++p) {
    momentum_scale.add(sums[0], g.mass[p] * speed(p));
    mass_scale.add(sums[1], g.mass[p]);
  }
  reduction.sum(sums);
  const double momentum = momentum_scale.value(sums[0]), mass = mass_scale.value(sums[1]);
  return mass > 0.0 ? momentum / mass : 0.0;
}

}  // namespace grainflow::collapse
