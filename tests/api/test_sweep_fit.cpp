// The sweep fits (api/sweep_fit.hpp) on synthetic sweeps with a known law: the recovered prefactor and
// exponent, the 95 % intervals covering the truth (and covering it about 95 % of the time), and the break
// point chosen by the data.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "grainflow/api/sweep_fit.hpp"

namespace grainflow::api {
namespace {

// Standard normal deviates from a fixed-seed mt19937_64 by Box-Muller (the engine's sequence is fixed by the
// C++ standard; std::normal_distribution's is not).
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : engine_(seed) {}
  double normal() {
    const double u1 = (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53;
    const double u2 = (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

// y = lambda a^alpha exp(sigma z) at each ratio, `seeds` runs per ratio (log-normal scatter between seeds).
std::vector<SweepPoint> sweep(const std::vector<double>& ratios, int seeds, double lambda, double alpha,
                              double sigma, Noise& noise) {
  std::vector<SweepPoint> p;
  for (double a : ratios)
    for (int s = 0; s < seeds; ++s)
      p.push_back({a, lambda * std::pow(a, alpha) * std::exp(sigma * noise.normal())});
  return p;
}

TEST(SweepFit, ExactPowerLawIsRecoveredToRounding) {
  std::vector<SweepPoint> p;
  for (double a : {0.5, 0.8, 1.2, 1.7}) p.push_back({a, 1.2 * a});
  const auto law = fit_power_law(p);
  ASSERT_TRUE(law);
  EXPECT_NEAR(law->lambda, 1.2, 1e-12);
  EXPECT_NEAR(law->alpha, 1.0, 1e-12);
  EXPECT_NEAR(law->sse, 0.0, 1e-24);
  EXPECT_EQ(law->n, 4u);
  EXPECT_DOUBLE_EQ(law->a_min, 0.5);
  EXPECT_DOUBLE_EQ(law->a_max, 1.7);
}

TEST(SweepFit, NoisySweepWithSeedsRecoversLambdaAndAlphaWithinItsInterval) {
  // Lube et al.'s upper law 1.9 a^(2/3), five ratios, three seeds, 5 % scatter between seeds.
  Noise noise(20050101);
  const auto p = sweep({3.0, 4.0, 5.5, 7.0, 10.0}, 3, 1.9, 2.0 / 3.0, 0.05, noise);
  const auto law = fit_power_law(p);
  ASSERT_TRUE(law && law->has_interval);
  std::printf("lambda %.4f [%.4f, %.4f], alpha %.4f [%.4f, %.4f]\n", law->lambda, law->lambda_lo,
              law->lambda_hi, law->alpha, law->alpha_lo, law->alpha_hi);
  EXPECT_LE(law->alpha_lo, 2.0 / 3.0);
  EXPECT_GE(law->alpha_hi, 2.0 / 3.0);
  EXPECT_LE(law->lambda_lo, 1.9);
  EXPECT_GE(law->lambda_hi, 1.9);
  // The expected standard error of alpha is sigma / sqrt(Sxx) = 0.05 / sqrt(3 * 0.80) ~ 0.032 here: the
  // estimate lies within 3 of them, and the interval is about 2 t s / sqrt(Sxx) wide (not degenerate).
  EXPECT_NEAR(law->alpha, 2.0 / 3.0, 0.1);
  EXPECT_NEAR(law->lambda, 1.9, 0.3);
  EXPECT_GT(law->alpha_hi - law->alpha_lo, 0.03);
  EXPECT_LT(law->alpha_hi - law->alpha_lo, 0.4);
}

TEST(SweepFit, IntervalsCoverTheTruthAbout95PercentOfTheTime) {
  // 2000 synthetic sweeps (4 ratios x 2 seeds, 8 % scatter): the 95 % intervals of alpha and of lambda cover
  // the true values in 95 % of them. The binomial standard deviation of the count is sqrt(2000 .95 .05) ~ 9.7
  // (0.49 %); 93.5 %..96.5 % is three of them either side.
  Noise noise(7);
  int alpha_in = 0, lambda_in = 0, fixed_in = 0;
  constexpr int trials = 2000;
  for (int k = 0; k < trials; ++k) {
    const auto p = sweep({0.5, 0.9, 1.3, 1.8}, 2, 1.2, 1.0, 0.08, noise);
    const auto law = fit_power_law(p);
    ASSERT_TRUE(law && law->has_interval);
    alpha_in += law->alpha_lo <= 1.0 && 1.0 <= law->alpha_hi;
    lambda_in += law->lambda_lo <= 1.2 && 1.2 <= law->lambda_hi;
    const auto fixed = fit_prefactor(p, 1.0);
    ASSERT_TRUE(fixed && fixed->has_interval);
    fixed_in += fixed->lambda_lo <= 1.2 && 1.2 <= fixed->lambda_hi;
  }
  std::printf("coverage: alpha %.4f, lambda %.4f, lambda at fixed alpha %.4f\n", alpha_in / double(trials),
              lambda_in / double(trials), fixed_in / double(trials));
  for (int in : {alpha_in, lambda_in, fixed_in}) {
    EXPECT_GE(in, static_cast<int>(0.935 * trials));
    EXPECT_LE(in, static_cast<int>(0.965 * trials));
  }
}

TEST(SweepFit, StudentQuantilesMatchTheTable) {
  // NIST/SEMATECH e-Handbook 1.3.6.7.2 (upper 0.025 critical values).
  EXPECT_NEAR(student_t_975(1), 12.706, 1e-3);
  EXPECT_NEAR(student_t_975(6), 2.447, 1e-3);
  EXPECT_NEAR(student_t_975(30), 2.042, 1e-3);
  EXPECT_NEAR(student_t_975(50), 2.009, 2e-3);
  EXPECT_NEAR(student_t_975(100), 1.984, 2e-3);
  EXPECT_NEAR(student_t_975(100000), 1.960, 1e-3);
}

TEST(SweepFit, TheDataChooseTheBreakBetweenTwoLaws) {
  // Lube et al. 2005's two laws joined where they cross: 1.2 a = 1.9 a^(2/3) at a* = (1.9/1.2)^3 = 3.97.
  const double a_cross = std::pow(1.9 / 1.2, 3.0);
  Noise noise(42);
  std::vector<SweepPoint> p;
  for (double a : {0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 14.0, 20.0})
    for (int s = 0; s < 2; ++s) {
      const double law = a <= a_cross ? 1.2 * a : 1.9 * std::pow(a, 2.0 / 3.0);
      p.push_back({a, law * std::exp(0.02 * noise.normal())});
    }
  const auto fit = fit_broken_power_law(p, std::nullopt);
  ASSERT_EQ(fit.break_rule, "data");
  ASSERT_EQ(fit.segments.size(), 2u);
  // The split falls between the ratios 3 and 5 that bracket a*, and the laws cross near a*.
  EXPECT_DOUBLE_EQ(fit.segments[0].a_max, 3.0);
  EXPECT_DOUBLE_EQ(fit.segments[1].a_min, 5.0);
  EXPECT_GE(fit.break_a, 3.0);
  EXPECT_LE(fit.break_a, 5.0);
  for (int i = 0; i < 2; ++i) {
    const double alpha = i == 0 ? 1.0 : 2.0 / 3.0, lambda = i == 0 ? 1.2 : 1.9;
    const auto& s = fit.segments[i];
    EXPECT_TRUE(s.alpha_lo <= alpha && alpha <= s.alpha_hi) << i << ": " << s.alpha;
    EXPECT_TRUE(s.lambda_lo <= lambda && lambda <= s.lambda_hi) << i << ": " << s.lambda;
  }
  // One law with noise: the information criterion keeps it whole.
  Noise other(43);
  const auto one =
      fit_broken_power_law(sweep({0.5, 1.0, 1.5, 2.0, 3.0, 5.0}, 2, 1.5, 0.9, 0.03, other), std::nullopt);
  EXPECT_EQ(one.break_rule, "none");
  ASSERT_EQ(one.segments.size(), 1u);
  EXPECT_TRUE(one.segments[0].alpha_lo <= 0.9 && 0.9 <= one.segments[0].alpha_hi);
  // A given break splits there (a <= break below), whatever the data.
  const auto given = fit_broken_power_law(p, 2.5);
  EXPECT_EQ(given.break_rule, "given");
  ASSERT_EQ(given.segments.size(), 2u);
  EXPECT_DOUBLE_EQ(given.segments[0].a_max, 2.0);
  EXPECT_DOUBLE_EQ(given.segments[1].a_min, 3.0);
}

TEST(SweepFit, OneLawGetsABreakAtMostAtTheTestsLevel) {
  // 1000 sweeps of one law (6 ratios x 2 seeds, 3 % scatter): the data choose a break in at most 5 % of them
  // (the test's level, Bonferroni over the splits, so fewer); 7 % allows three binomial standard deviations.
  // Two laws with a clear kink (1.2 a below 2.5, 1.2 * 2.5^(1/3) a^(2/3) above, 3 % scatter, 8 ratios x 2
  // seeds) are split in most of 200 sweeps.
  Noise noise(11);
  int broken = 0;
  for (int k = 0; k < 1000; ++k)
    broken +=
        fit_broken_power_law(sweep({0.5, 1.0, 1.5, 2.0, 3.0, 5.0}, 2, 1.5, 0.9, 0.03, noise), std::nullopt)
            .break_rule == "data";
  int found = 0;
  for (int k = 0; k < 200; ++k) {
    std::vector<SweepPoint> p;
    for (double a : {0.5, 0.8, 1.2, 1.8, 3.0, 5.0, 8.0, 12.0})
      for (int s = 0; s < 2; ++s)
        p.push_back({a, (a <= 2.5 ? 1.2 * a : 1.2 * std::cbrt(2.5) * std::pow(a, 2.0 / 3.0)) *
                            std::exp(0.03 * noise.normal())});
    found += fit_broken_power_law(p, std::nullopt).break_rule == "data";
  }
  std::printf("break chosen: %d of 1000 one-law sweeps, %d of 200 two-law sweeps\n", broken, found);
  EXPECT_LE(broken, 70);
  EXPECT_GE(found, 180);
}

TEST(SweepFit, SeedSpreadAndTheAnalysisDocument) {
  std::vector<SweepRun> runs;
  const double values[3] = {1.0, 1.2, 1.4};
  for (int s = 0; s < 3; ++s) runs.push_back({1.0, s + 1, values[s], 0.5, std::nullopt});
  for (int s = 0; s < 3; ++s) runs.push_back({2.0, s + 1, 2.0 * values[s], 0.8, 4.0 + s});
  runs.push_back({3.0, 1, std::nullopt, std::nullopt, std::nullopt});  // a run that has not finished
  const auto spread = ratio_spread(std::vector<SweepPoint>{{1.0, 1.0}, {1.0, 1.2}, {1.0, 1.4}});
  ASSERT_EQ(spread.size(), 1u);
  EXPECT_NEAR(spread[0].mean, 1.2, 1e-12);
  EXPECT_NEAR(spread[0].sd, 0.2, 1e-12);
  EXPECT_NEAR(spread[0].ci95, 4.3027 * 0.2 / std::sqrt(3.0), 1e-9);
  const auto j = sweep_analysis(runs, {});
  EXPECT_EQ(j["runs"], 7);
  EXPECT_EQ(j["runs_with_T_stop"], 3);
  const auto& r = j["quantities"]["runout_over_l0"];
  ASSERT_EQ(r["points"].size(), 2u);
  EXPECT_NEAR(r["points"][1]["mean"].get<double>(), 2.4, 1e-12);
  EXPECT_EQ(r["fit"]["break_rule"], "none");
  // Six runs at two ratios with the same relative spread: alpha = 1 exactly, lambda = geometric mean 1.19.
  EXPECT_NEAR(r["fit"]["segments"][0]["alpha"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(r["fit"]["segments"][0]["lambda"].get<double>(), std::cbrt(1.0 * 1.2 * 1.4), 1e-12);
  EXPECT_TRUE(r["fit"]["segments"][0]["alpha_ci95"].is_array());
  // T_stop at one ratio only: no law.
  EXPECT_TRUE(j["quantities"]["T_stop"]["fit"]["segments"].empty());
  EXPECT_FALSE(j["references"].empty());
}

}  // namespace
}  // namespace grainflow::api
