#pragma once
// Power-law fits of an aspect-ratio sweep: y = lambda a^alpha, by least squares on ln y = ln lambda +
// alpha ln a, below and above a break point (chosen by the data, or given), with 95 % intervals from the
// runs' scatter about the law (seeds and ratios), beside the published quasi-2-D laws. Used by the daemon's
// GET /api/v1/sweeps/{id} ("analysis"), which the CLI and the dashboard show.
//
// Intervals (ordinary least squares, e.g. Draper & Smith, Applied Regression Analysis, ch. 1 and 3): with
// x = ln a, Y = ln y, n runs, Sxx = sum (x - mean x)^2 and s^2 = SSE / (n - 2),
//   alpha: alpha_hat +- t s / sqrt(Sxx),     ln lambda: b_hat +- t s sqrt(1/n + mean(x)^2 / Sxx),
// t the two-sided 95 % Student quantile with n - 2 degrees of freedom; the lambda interval is the exponential
// of the ln lambda one. With the exponent fixed at a published alpha0, ln lambda = mean(Y - alpha0 x) +- t
// s / sqrt(n), t with n - 1 degrees of freedom. A segment with n = 2 (or all runs at one ratio) has no
// interval. Runs with y <= 0 or without a value are left out (counted).
//
// Break chosen by the data: every split between two consecutive distinct ratios that leaves at least two
// distinct ratios on each side is fitted; the split of the smallest total SSE is kept when the F test of the
// two laws against one, F = ((SSE_1 - SSE_2)/2) / (SSE_2/(n - 4)), exceeds the F(2, n - 4) quantile at 5 %
// shared among the m candidate splits (Bonferroni, 0.05/m); the break is where the two laws cross if that
// lies between the split's ratios, else their geometric mean. Otherwise, and with fewer than four distinct
// ratios or five runs, one law.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace grainflow::api {

struct SweepPoint {
  double a = 0.0;  // aspect ratio h0 / l0
  double y = 0.0;
};

struct PowerLaw {
  double a_min = 0.0, a_max = 0.0;
  std::size_t n = 0, ratios = 0;  // runs and distinct ratios fitted
  double lambda = 0.0, alpha = 0.0;
  bool has_interval = false;  // n > 2 and at least two distinct ratios
  double lambda_lo = 0.0, lambda_hi = 0.0, alpha_lo = 0.0, alpha_hi = 0.0;
  double sse = 0.0;  // sum of squared residuals of ln y
};

// The least-squares law through the points (at least two runs at two distinct ratios; else nullopt).
std::optional<PowerLaw> fit_power_law(std::span<const SweepPoint> points);

struct FixedExponentFit {
  double alpha = 0.0;  // the fixed exponent
  std::size_t n = 0;
  double lambda = 0.0;
  bool has_interval = false;  // n > 1
  double lambda_lo = 0.0, lambda_hi = 0.0;
};
std::optional<FixedExponentFit> fit_prefactor(std::span<const SweepPoint> points, double alpha);

struct BrokenPowerLaw {
  std::string break_rule;          // "none" (one law), "data" (chosen by the data) or "given"
  double break_a = 0.0;            // meaningful unless break_rule == "none"
  std::vector<PowerLaw> segments;  // below (a <= break_a), above; one when break_rule == "none"
  std::size_t left_out = 0;        // runs with y <= 0 or not finite
};
BrokenPowerLaw fit_broken_power_law(std::span<const SweepPoint> points, std::optional<double> given_break);

// Two-sided 95 % quantile t_{0.975} of Student's t with `dof` >= 1 degrees of freedom.
double student_t_975(std::int64_t dof);

struct RatioSpread {
  double a = 0.0;
  std::size_t n = 0;
  double mean = 0.0, sd = 0.0;  // sd: sample standard deviation over the seeds (0 for one)
  double ci95 = 0.0;            // half-width t_{n-1} sd / sqrt(n) of the mean (0 for one seed)
};
// Mean and spread of the seeds at each distinct ratio (ascending a).
std::vector<RatioSpread> ratio_spread(std::span<const SweepPoint> points);

// One run of a sweep as the analysis sees it (a value is absent when the run has none, e.g. no T_stop).
struct SweepRun {
  double a = 0.0;
  std::int64_t seed = 0;
  std::optional<double> runout_over_l0;  // (L_inf - L0) / L0
  std::optional<double> height_over_l0;  // H_inf / L0
  std::optional<double> T_stop;
};
struct SweepBreaks {
  std::optional<double> runout, height, T_stop;  // given breaks; nullopt = chosen by the data
};
// {"quantities": {runout_over_l0 | height_over_l0 | T_stop: {"points": [...], "fit": {...}}}, "references"}
nlohmann::json sweep_analysis(std::span<const SweepRun> runs, const SweepBreaks& breaks);

// The published quasi-2-D laws the fits are shown beside (also in the analysis' "references").
nlohmann::json published_laws();

}  // namespace grainflow::api
