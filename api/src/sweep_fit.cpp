#include "grainflow/api/sweep_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace grainflow::api {
namespace {

using nlohmann::json;

struct LogPoint {
  double x, y;  // ln a, ln y
  double a;     // a itself (the reported ranges are the ratios as given)
};

std::vector<LogPoint> to_log(std::span<const SweepPoint> points, std::size_t* left_out = nullptr) {
  std::vector<LogPoint> out;
  for (const auto& p : points) {
    if (std::isfinite(p.a) && std::isfinite(p.y) && p.a > 0.0 && p.y > 0.0)
      out.push_back({std::log(p.a), std::log(p.y), p.a});
    else if (left_out)
      ++*left_out;
  }
  return out;
}

std::size_t distinct(std::span<const LogPoint> p) {
  std::vector<double> x;
  for (const auto& q : p) x.push_back(q.x);
  std::sort(x.begin(), x.end());
  return static_cast<std::size_t>(std::unique(x.begin(), x.end()) - x.begin());
}

std::optional<PowerLaw> fit_log(std::span<const LogPoint> p) {
  const std::size_t n = p.size();
  if (n < 2 || distinct(p) < 2) return std::nullopt;
  double mx = 0.0, my = 0.0;
  for (const auto& q : p) mx += q.x, my += q.y;
  mx /= static_cast<double>(n), my /= static_cast<double>(n);
  double sxx = 0.0, sxy = 0.0;
  for (const auto& q : p) sxx += (q.x - mx) * (q.x - mx), sxy += (q.x - mx) * (q.y - my);
  PowerLaw law;
  law.n = n;
  law.ratios = distinct(p);
  law.alpha = sxy / sxx;
  const double b = my - law.alpha * mx;
  law.lambda = std::exp(b);
  law.a_min = p.front().a, law.a_max = law.a_min;
  for (const auto& q : p) {
    const double e = q.y - b - law.alpha * q.x;
    law.sse += e * e;
    law.a_min = std::min(law.a_min, q.a), law.a_max = std::max(law.a_max, q.a);
  }
  if (n > 2) {
    const double s = std::sqrt(law.sse / static_cast<double>(n - 2));
    const double t = student_t_975(static_cast<std::int64_t>(n) - 2);
    const double se_alpha = s / std::sqrt(sxx);
    const double se_b = s * std::sqrt(1.0 / static_cast<double>(n) + mx * mx / sxx);
    law.has_interval = true;
    law.alpha_lo = law.alpha - t * se_alpha, law.alpha_hi = law.alpha + t * se_alpha;
    law.lambda_lo = std::exp(b - t * se_b), law.lambda_hi = std::exp(b + t * se_b);
  }
  return law;
}

// The upper 1 - p quantile of Fisher's F with (2, nu) degrees of freedom, in closed form: its distribution
// function is 1 - (1 + 2 x / nu)^(-nu/2), so x = (nu/2) (p^(-2/nu) - 1).
double f2_quantile(double p, double nu) {
  return 0.5 * nu * (std::pow(p, -2.0 / nu) - 1.0);
}

json interval(bool has, double lo, double hi) {
  return has ? json::array({lo, hi}) : json();
}

json law_json(const PowerLaw& law) {
  return {{"a_min", law.a_min},
          {"a_max", law.a_max},
          {"runs", law.n},
          {"ratios", law.ratios},
          {"lambda", law.lambda},
          {"lambda_ci95", interval(law.has_interval, law.lambda_lo, law.lambda_hi)},
          {"alpha", law.alpha},
          {"alpha_ci95", interval(law.has_interval, law.alpha_lo, law.alpha_hi)},
          {"rms_log_residual", std::sqrt(law.sse / static_cast<double>(law.n))}};
}

// The published exponents of a quantity below and above its break (fixed-exponent prefactor fits).
struct PublishedExponents {
  std::optional<double> below, above;
};

json quantity_json(std::span<const SweepPoint> points, std::optional<double> given, PublishedExponents exps) {
  json out;
  json spread = json::array();
  for (const auto& r : ratio_spread(points))
    spread.push_back(
        {{"aspect_ratio", r.a}, {"runs", r.n}, {"mean", r.mean}, {"sd", r.sd}, {"ci95", r.ci95}});
  out["points"] = spread;
  const BrokenPowerLaw fit = fit_broken_power_law(points, given);
  json f = {{"break_rule", fit.break_rule},
            {"break", fit.break_rule == "none" ? json() : json(fit.break_a)},
            {"left_out", fit.left_out}};
  json segments = json::array();
  for (std::size_t i = 0; i < fit.segments.size(); ++i) {
    json s = law_json(fit.segments[i]);
    // The prefactor at the published exponent of this side (below the break: the first, above: the
    // second; one law over the whole sweep: none, the published laws having a break).
    std::optional<double> alpha0;
    if (fit.segments.size() == 2) alpha0 = i == 0 ? exps.below : exps.above;
    if (alpha0) {
      std::vector<SweepPoint> in;
      for (const auto& p : points)
        if (p.a >= fit.segments[i].a_min && p.a <= fit.segments[i].a_max) in.push_back(p);
      if (const auto fixed = fit_prefactor(in, *alpha0))
        s["fixed_alpha"] = {
            {"alpha", fixed->alpha},
            {"lambda", fixed->lambda},
            {"lambda_ci95", interval(fixed->has_interval, fixed->lambda_lo, fixed->lambda_hi)}};
    }
    segments.push_back(s);
  }
  f["segments"] = segments;
  out["fit"] = f;
  return out;
}

}  // namespace

double student_t_975(std::int64_t dof) {
  // t_{0.975, nu} for nu = 1..30 (NIST/SEMATECH e-Handbook of Statistical Methods, table 1.3.6.7.2), then
  // 40, 60, 120 and the normal 1.95996 at infinity, linear in 1/nu between them.
  static constexpr double table[30] = {12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060,
                                       2.2622,  2.2281, 2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199,
                                       2.1098,  2.1009, 2.0930, 2.0860, 2.0796, 2.0739, 2.0687, 2.0639,
                                       2.0595,  2.0555, 2.0518, 2.0484, 2.0452, 2.0423};
  if (dof < 1) return std::numeric_limits<double>::quiet_NaN();
  if (dof <= 30) return table[dof - 1];
  static constexpr double nu[5] = {30.0, 40.0, 60.0, 120.0, std::numeric_limits<double>::infinity()};
  static constexpr double t[5] = {2.0423, 2.0211, 2.0003, 1.9799, 1.95996};
  const double inv = 1.0 / static_cast<double>(dof);
  for (int k = 0; k < 4; ++k) {
    const double i0 = 1.0 / nu[k], i1 = 1.0 / nu[k + 1];
    if (inv <= i0 && inv >= i1) return t[k + 1] + (t[k] - t[k + 1]) * (inv - i1) / (i0 - i1);
  }
  return t[4];
}

std::optional<PowerLaw> fit_power_law(std::span<const SweepPoint> points) {
  const auto p = to_log(points);
  return fit_log(p);
}

std::optional<FixedExponentFit> fit_prefactor(std::span<const SweepPoint> points, double alpha) {
  const auto p = to_log(points);
  if (p.empty()) return std::nullopt;
  const std::size_t n = p.size();
  double mean = 0.0;
  for (const auto& q : p) mean += q.y - alpha * q.x;
  mean /= static_cast<double>(n);
  FixedExponentFit f;
  f.alpha = alpha;
  f.n = n;
  f.lambda = std::exp(mean);
  if (n > 1) {
    double ss = 0.0;
    for (const auto& q : p) ss += (q.y - alpha * q.x - mean) * (q.y - alpha * q.x - mean);
    const double half = student_t_975(static_cast<std::int64_t>(n) - 1) *
                        std::sqrt(ss / static_cast<double>(n - 1) / static_cast<double>(n));
    f.has_interval = true;
    f.lambda_lo = std::exp(mean - half), f.lambda_hi = std::exp(mean + half);
  }
  return f;
}

BrokenPowerLaw fit_broken_power_law(std::span<const SweepPoint> points, std::optional<double> given_break) {
  BrokenPowerLaw out;
  auto p = to_log(points, &out.left_out);
  std::stable_sort(p.begin(), p.end(), [](const LogPoint& a, const LogPoint& b) { return a.x < b.x; });
  auto split_at = [&p](double x_break) {
    const auto it =
        std::upper_bound(p.begin(), p.end(), x_break, [](double v, const LogPoint& q) { return v < q.x; });
    return static_cast<std::size_t>(it - p.begin());
  };
  if (given_break) {
    out.break_rule = "given";
    out.break_a = *given_break;
    const std::size_t k = split_at(std::log(*given_break));
    const std::span<const LogPoint> all(p);
    if (auto below = fit_log(all.subspan(0, k))) out.segments.push_back(*below);
    if (auto above = fit_log(all.subspan(k))) out.segments.push_back(*above);
    return out;
  }
  out.break_rule = "none";
  const auto single = fit_log(p);
  if (!single) return out;
  out.segments.push_back(*single);
  std::vector<double> xs;
  for (const auto& q : p) xs.push_back(q.x);
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  if (xs.size() < 4) return out;
  double best_sse = std::numeric_limits<double>::infinity();
  std::size_t best = 0;
  std::optional<PowerLaw> best_below, best_above;
  double candidates = 0.0;
  for (std::size_t j = 1; j + 2 <= xs.size() - 1; ++j) {  // below: xs[0..j], above: xs[j+1..]
    const std::size_t k = split_at(xs[j]);
    const std::span<const LogPoint> all(p);
    const auto below = fit_log(all.subspan(0, k));
    const auto above = fit_log(all.subspan(k));
    if (!below || !above) continue;
    candidates += 1.0;
    if (below->sse + above->sse < best_sse) {
      best_sse = below->sse + above->sse;
      best = j;
      best_below = below, best_above = above;
    }
  }
  // Two laws (four coefficients) against one (two): F = ((SSE_1 - SSE_2) / 2) / (SSE_2 / (n - 4)), at 5 %
  // shared by the candidate splits (Bonferroni: the best of m splits is tested at 0.05 / m).
  if (!best_below || p.size() < 5) return out;
  const double nu = static_cast<double>(p.size() - 4);
  const double drop = single->sse - best_sse;
  const bool significant =
      best_sse > 0.0 ? drop / 2.0 / (best_sse / nu) > f2_quantile(0.05 / candidates, nu) : single->sse > 0.0;
  if (!significant) return out;
  out.break_rule = "data";
  out.segments = {*best_below, *best_above};
  // Where the laws cross: ln a* = (ln lambda_2 - ln lambda_1) / (alpha_1 - alpha_2).
  const double lo = xs[best], hi = xs[best + 1];
  double x_cross = std::numeric_limits<double>::quiet_NaN();
  if (best_below->alpha != best_above->alpha)
    x_cross = (std::log(best_above->lambda) - std::log(best_below->lambda)) /
              (best_below->alpha - best_above->alpha);
  out.break_a =
      std::exp(std::isfinite(x_cross) && x_cross >= lo && x_cross <= hi ? x_cross : 0.5 * (lo + hi));
  return out;
}

std::vector<RatioSpread> ratio_spread(std::span<const SweepPoint> points) {
  std::vector<SweepPoint> p;
  for (const auto& q : points)
    if (std::isfinite(q.a) && std::isfinite(q.y)) p.push_back(q);
  std::stable_sort(p.begin(), p.end(), [](const SweepPoint& a, const SweepPoint& b) { return a.a < b.a; });
  std::vector<RatioSpread> out;
  for (std::size_t i = 0; i < p.size();) {
    std::size_t j = i;
    RatioSpread r;
    r.a = p[i].a;
    double sum = 0.0;
    while (j < p.size() && p[j].a == r.a) sum += p[j++].y;
    r.n = j - i;
    r.mean = sum / static_cast<double>(r.n);
    if (r.n > 1) {
      double ss = 0.0;
      for (std::size_t k = i; k < j; ++k) ss += (p[k].y - r.mean) * (p[k].y - r.mean);
      r.sd = std::sqrt(ss / static_cast<double>(r.n - 1));
      r.ci95 = student_t_975(static_cast<std::int64_t>(r.n) - 1) * r.sd / std::sqrt(static_cast<double>(r.n));
    }
    out.push_back(r);
    i = j;
  }
  return out;
}

json published_laws() {
  // Prefactors and exponents as their papers give them (lambda null: a proportionality only).
  return json::array({
      {{"name", "Lube et al. 2005"},
       {"quantity", "runout_over_l0"},
       {"laws", json::array({{{"a_max", 1.8}, {"lambda", 1.2}, {"alpha", 1.0}},
                             {{"a_min", 2.8}, {"lambda", 1.9}, {"alpha", 2.0 / 3.0}}})}},
      {{"name", "Lajeunesse et al. 2005"},
       {"quantity", "runout_over_l0"},
       {"laws", json::array({{{"a_max", 3.0}, {"lambda", 1.8}, {"alpha", 1.0}},
                             {{"a_min", 3.0}, {"lambda", 2.3}, {"alpha", 2.0 / 3.0}}})}},
      {{"name", "Lajeunesse et al. 2005"},
       {"quantity", "height_over_l0"},
       {"laws", json::array({{{"a_max", 0.7}, {"lambda", nullptr}, {"alpha", 1.0}},
                             {{"a_min", 0.7}, {"lambda", nullptr}, {"alpha", 1.0 / 3.0}}})}},
      {{"name", "Balmforth & Kerswell 2005, wide channel"},
       {"quantity", "runout_over_l0"},
       {"laws", json::array({{{"lambda", nullptr}, {"alpha", 0.9}, {"alpha_uncertainty", 0.1}}})}},
      {{"name", "Balmforth & Kerswell 2005, narrow slot"},
       {"quantity", "runout_over_l0"},
       {"laws", json::array({{{"lambda", nullptr}, {"alpha", 0.65}, {"alpha_uncertainty", 0.05}}})}},
  });
}

json sweep_analysis(std::span<const SweepRun> runs, const SweepBreaks& breaks) {
  std::vector<SweepPoint> runout, height, stop;
  std::size_t stopped = 0;
  for (const auto& r : runs) {
    if (r.runout_over_l0) runout.push_back({r.a, *r.runout_over_l0});
    if (r.height_over_l0) height.push_back({r.a, *r.height_over_l0});
    if (r.T_stop) stop.push_back({r.a, *r.T_stop}), ++stopped;
  }
  json q;
  q["runout_over_l0"] = quantity_json(runout, breaks.runout, {1.0, 2.0 / 3.0});
  q["height_over_l0"] = quantity_json(height, breaks.height, {1.0, 1.0 / 3.0});
  q["T_stop"] = quantity_json(stop, breaks.T_stop, {});
  return {
      {"law", "y = lambda a^alpha, least squares on ln y; 95 % intervals (Student t) from the runs' scatter"},
      {"runs", runs.size()},
      {"runs_with_T_stop", stopped},
      {"quantities", q},
      {"references", published_laws()}};
}

}  // namespace grainflow::api
