#pragma once
// Sums over grains that do not depend on the order of their terms.
//
// A floating-point sum depends on the order of its terms: the same grains split in another way among MPI
// ranks (each rank summing its own, then the parts added) would give other last bits, so a run's series
// would change with its rank count although its grains do not. Here each term t is instead rounded to a
// multiple of a fixed quantum q = 2^e and added as a 128-bit integer, round(t / q). Integer addition is
// associative, so a sum is the same bits for any order of its terms and any split into parts; its value,
// q * (sum of the integers), is then rounded to a double once.
//
// The quantum comes from a scale, an upper bound of the terms' sizes taken over all parts (the largest
// grain's volume, the largest grain energy): q = 2^(ilogb(scale) - 56). The largest terms keep 56 bits (a
// double keeps 53); smaller ones keep fewer, down to none for a term below q/2, which is 2^-57 of the
// largest and so below the rounding of the sum. A term is converted to a 64-bit integer (one instruction)
// and added to the 128-bit one, so 2^70 terms of the scale's size fit. A term beyond 2^62 q (a scale that
// was 32 times too small) or not finite (a NaN velocity) marks the sum out of range: its value is NaN.
#include <cmath>
#include <cstdint>

namespace grainflow::collapse {

__extension__ typedef __int128 ExactInt;  // a GCC and Clang extension (-Wpedantic asks for the marker)

// A sum in progress; a plain aggregate, so that arrays of it go through MPI as bytes.
struct ExactSum {
  ExactInt fixed = 0;             // the terms in units of the quantum, each rounded to nearest
  std::int64_t out_of_range = 0;  // terms the integer could not hold
};

// Adds the parts `from` into `into` (the integers and the counts out of range): the reduction of a sum's
// parts, in any order.
void combine(ExactSum& into, const ExactSum& from);

// The quantum of a kind of sum, from its scale.
class ExactScale {
 public:
  // `scale`: a bound of the terms' sizes, > 0 and finite; anything else (no grains, say) takes 1.
  explicit ExactScale(double scale);

  // The term in units of the quantum, rounded to nearest (the default rounding mode; an integral double
  // converts exactly); false for a term out of range.
  bool to_units(double term, std::int64_t& units) const {
    const double u = term * to_fixed_;                  // a multiplication by a power of two: exact
    if (!(std::fabs(u) < kLargestUnits)) return false;  // NaN, infinite or too large
    units = std::llrint(u);
    return true;
  }
  void add(ExactSum& sum, double term) const {
    std::int64_t u = 0;
    if (to_units(term, u))
      sum.fixed += u;
    else
      ++sum.out_of_range;
  }
  // The sum's value: its integer times the quantum, rounded to a double once; NaN when out of range.
  double value(const ExactSum& sum) const;

  static constexpr int kBitsBelowScale = 56;
  static constexpr double kLargestUnits = 0x1p62;  // |units| below this converts to a 64-bit integer

 private:
  int exponent_ = 0;       // e of the quantum 2^e
  double to_fixed_ = 1.0;  // 2^-e
};

}  // namespace grainflow::collapse
