#pragma once
// Damping from the coefficient of restitution: the ratio that both normal parts turn into their dashpots.
//   beta = ln e / sqrt(ln^2 e + pi^2)   (<= 0; e = 1 gives 0)   (LIGGGHTS MODEL_PARAMS::createBetaEff)
// A linear spring-dashpot with gamma = -2 beta sqrt(m* k) rebounds with exactly e; the Hertz spring takes
// gamma = -2 sqrt(5/6) beta sqrt(S m*), S = 2 Y* sqrt(R* dn) (Tsuji et al. 1992, as LIGGGHTS).
#include <cmath>
#include <numbers>

namespace grainflow::dem {

inline double restitution_beta(double restitution) {
  const double le = std::log(restitution);
  return le / std::sqrt(le * le + std::numbers::pi * std::numbers::pi);
}

}  // namespace grainflow::dem
