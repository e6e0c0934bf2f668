// The order-independent sums of the grain measures (collapse/exact_sum.hpp).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "grainflow/solver/collapse/exact_sum.hpp"

namespace grainflow::collapse {
namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Terms spread over 12 decades, as a profile bin's shares of grains are (a sliver to a whole grain).
std::vector<double> spread_terms(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t(n);
  for (double& v : t) v = 2.7e-10 * std::pow(10.0, -12.0 * u(rng));
  return t;
}

double exact_value(const std::vector<double>& terms, const ExactScale& scale) {
  ExactSum s;
  for (double t : terms) scale.add(s, t);
  return scale.value(s);
}

TEST(ExactSum, TheSumIsTheSameBitsForAnyOrderAndAnySplitIntoParts) {
  std::vector<double> terms = spread_terms(20000, 1);
  const ExactScale scale(2.7e-10);
  const double reference = exact_value(terms, scale);
  std::mt19937_64 rng(7);
  bool some_plain_sum_differs = false;
  const double plain = std::accumulate(terms.begin(), terms.end(), 0.0);
  for (int trial = 0; trial < 6; ++trial) {
    std::shuffle(terms.begin(), terms.end(), rng);
    EXPECT_TRUE(same_bits(exact_value(terms, scale), reference)) << "order " << trial;
    // Split into 1 + trial parts at random points, each summed alone, then combined in reverse order.
    std::vector<std::size_t> cuts = {0, terms.size()};
    for (int k = 0; k < trial; ++k)
      cuts.push_back(std::uniform_int_distribution<std::size_t>(0, terms.size())(rng));
    std::sort(cuts.begin(), cuts.end());
    std::vector<ExactSum> parts(cuts.size() - 1);
    for (std::size_t p = 0; p + 1 < cuts.size(); ++p)
      for (std::size_t i = cuts[p]; i < cuts[p + 1]; ++i) scale.add(parts[p], terms[i]);
    ExactSum whole;
    for (std::size_t p = parts.size(); p-- > 0;) combine(whole, parts[p]);
    EXPECT_TRUE(same_bits(scale.value(whole), reference)) << "split " << trial;
    // The control: the plain double sum of the same terms does change with their order.
    const double shuffled_plain = std::accumulate(terms.begin(), terms.end(), 0.0);
    some_plain_sum_differs = some_plain_sum_differs || !same_bits(shuffled_plain, plain);
  }
  EXPECT_TRUE(some_plain_sum_differs) << "the terms do not exercise the order of a plain sum";
}

TEST(ExactSum, TheValueIsTheTrueSumToTheQuantumOfEachTerm) {
  const std::vector<double> terms = spread_terms(20000, 2);
  const ExactScale scale(2.7e-10);
  // A long double sum of the terms in increasing size is accurate to ~n 2^-64 of the sum; each exact term
  // is rounded to the quantum 2^(ilogb(2.7e-10) - 56), so the two agree to n quantum / 2 plus that.
  std::vector<double> sorted = terms;
  std::sort(sorted.begin(), sorted.end());
  long double reference = 0.0L;
  for (double t : sorted) reference += t;
  const double quantum = std::ldexp(1.0, std::ilogb(2.7e-10) - ExactScale::kBitsBelowScale);
  const double bound =
      0.5 * quantum * static_cast<double>(terms.size()) + 1e-18 * static_cast<double>(reference);
  EXPECT_NEAR(exact_value(terms, scale), static_cast<double>(reference), bound);
  EXPECT_LT(bound, 1e-14 * static_cast<double>(reference)) << "the bound is tighter than a double sum's";
  // Sums of values that a double holds exactly are exact.
  ExactSum count;
  const ExactScale one(1.0);
  for (int i = 0; i < 1000; ++i) one.add(count, 1.0);
  EXPECT_EQ(one.value(count), 1000.0);
}

TEST(ExactSum, ATermThatIsNotFiniteOrFarOverTheScaleMakesTheSumNaN) {
  const ExactScale scale(1.0);
  ExactSum a;
  scale.add(a, 1.0);
  scale.add(a, std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(std::isnan(scale.value(a)));
  ExactSum b;
  scale.add(b, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(scale.value(b)));
  ExactSum c;
  scale.add(c, 0x1p5);  // 32 times the scale: still exact
  EXPECT_EQ(scale.value(c), 0x1p5);
  scale.add(c, 0x1p7);  // 128 times: beyond the 2^62 units a term's 64-bit integer holds
  EXPECT_TRUE(std::isnan(scale.value(c)));
  ExactSum d;
  combine(d, c);
  EXPECT_TRUE(std::isnan(scale.value(d))) << "a part out of range makes the whole out of range";
}

}  // namespace
}  // namespace grainflow::collapse
