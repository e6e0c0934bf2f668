#include "grainflow/solver/collapse/exact_sum.hpp"

#include <limits>

namespace grainflow::collapse {

void combine(ExactSum& into, const ExactSum& from) {
  into.fixed += from.fixed;
  into.out_of_range += from.out_of_range;
}

ExactScale::ExactScale(double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) scale = 1.0;
  exponent_ = std::ilogb(scale) - kBitsBelowScale;
  to_fixed_ = std::ldexp(1.0, -exponent_);
}

double ExactScale::value(const ExactSum& sum) const {
  if (sum.out_of_range > 0) return std::numeric_limits<double>::quiet_NaN();
  // The conversion rounds to nearest once; the scaling by 2^e is exact.
  return std::ldexp(static_cast<double>(sum.fixed), exponent_);
}

}  // namespace grainflow::collapse
