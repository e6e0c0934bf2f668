// The deposit fronts (collapse/front.hpp) and the deposit rest criterion (collapse/rest_criterion.hpp) on
// grain arrangements and sample sequences with known answers.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "grainflow/solver/collapse/diagnostics.hpp"
#include "grainflow/solver/collapse/front.hpp"
#include "grainflow/solver/collapse/rest_criterion.hpp"

namespace grainflow::collapse {
namespace {

constexpr double d = 0.001;
constexpr double r = 0.5 * d;

struct Grains {
  std::vector<double> x, y, z, radius, vx, vy, vz, mass;
  void add(double px, double pz, double v = 0.0) {
    x.push_back(px);
    y.push_back(0.5 * d);
    z.push_back(pz);
    radius.push_back(r);
    vx.push_back(v);
    vy.push_back(0.0);
    vz.push_back(0.0);
    mass.push_back(2500.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r);
  }
  GrainState state() const { return {x, y, z, radius, vx, vy, vz, mass}; }
};

// A one-grain-wide slab (slab_width = d): a 2 d bin holds two grains per layer, so one grain is half a bin.
ProfileSettings slab() {
  ProfileSettings s;
  s.tank_length = 0.2;
  s.slab_width = d;
  s.grain_diameter = d;
  s.phi0 = std::numbers::pi / 6.0;  // simple cubic
  return s;
}

// A deposit as a collapse leaves it: a 30 d x 6 d simple-cubic body, then a one-grain-thick tail from 30 d to
// 44 d whose grains sit 0.02 d into the floor (soft grains), so the tail's surface h = 0.984 d lies just
// under the one-grain threshold of the threshold front. `lift` raises the last tail grain (the vibrating
// one); `outliers` adds three grains ahead, 16 d and more beyond the tail's end.
Grains deposit(double lift, bool outliers, double shift_x = 0.0) {
  Grains g;
  for (int i = 0; i < 30; ++i)
    for (int k = 0; k < 6; ++k) g.add((i + 0.5) * d, (k + 0.5) * d);
  for (int i = 30; i < 44; ++i)
    g.add((i + 0.5) * d + (i == 43 ? shift_x : 0.0), 0.48 * d + (i == 43 ? lift : 0.0));
  if (outliers)
    for (double xo : {60.5, 63.0, 70.0}) g.add(xo * d, 0.48 * d);
  return g;
}

TEST(DepositFront, IgnoresGrainsAheadAndHoldsStillWhileTheTipGrainVibrates) {
  const auto s = slab();
  ASSERT_NEAR(profile_bin_width(s), 2 * d, 1e-12);
  std::vector<double> threshold, connected;
  for (int step = 0; step < 6; ++step) {  // the tip grain up 0.1 d, down, up, ...
    const Grains g = deposit(step % 2 == 1 ? 0.1 * d : 0.0, true);
    const auto profile = surface_profile(g.state(), s);
    threshold.push_back(measure_collapse(g.state(), s, profile).front_x);
    connected.push_back(deposit_front(g.state(), s).connected_x);
  }
  // The scenario reproduces the jumping front: the tail's last bin crosses h = d with the tip grain up
  // (h 0.984 d -> 1.021 d for a 0.1 d lift, from the exact cap volumes), so the threshold front jumps from
  // the body's end (~31 d) to the tip (~43 d) and back.
  EXPECT_GT(threshold[1] - threshold[0], 10 * d);
  EXPECT_GT(threshold[1] - threshold[2], 10 * d);
  // The connected deposit: the tail's bins hold two grains each, e = (2 pi/6 d^3) / (phi0 2 d d) = d, the
  // bin after it none, so the front lies half way, at 43 d + 2 d (d - d/2) / d = 44 d, whatever the tip
  // grain's height; the grains ahead (behind empty bins) do not count.
  for (double f : connected) EXPECT_NEAR(f, 44 * d, 1e-12);
  EXPECT_EQ(deposit_front(deposit(0.0, false).state(), s).connected_x, connected[0]);
  // A vibration of the tip grain along x by 0.05 d moves it by less than that amplitude.
  EXPECT_NEAR(deposit_front(deposit(0.0, true, 0.05 * d).state(), s).connected_x, 44 * d, 0.05 * d);
}

TEST(DepositFront, ASparseTailIsNotPartOfTheDepositAThinningOneIs) {
  // A slab two grains wide: a bin of 2 d holds four grains per simple-cubic layer (e = d). A body of 20 d x
  // 4 d, then 20 d of a tail with `per_four` of every four monolayer grains present (e = per_four d / 4).
  auto s = slab();
  s.slab_width = 2 * d;
  auto deposit_with_tail = [](int per_four) {
    Grains g;
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 4; ++k) {
          g.add((i + 0.5) * d, (k + 0.5) * d);
          g.y.back() = (j + 0.5) * d;
        }
    for (int b = 10; b < 20; ++b)  // tail bins [2b d, (2b + 2) d)
      for (int slot = 0; slot < per_four; ++slot) {
        g.add((2 * b + slot % 2 + 0.5) * d, 0.5 * d);
        g.y.back() = (slot / 2 + 0.5) * d;
      }
    return g;
  };
  // Sparse (one grain in four, e = d/4): the front is the body's end, where e falls from 4 d to d/4:
  // 19 d + 2 d (4 d - d/2) / (4 d - d/4) = 20.87 d.
  EXPECT_NEAR(deposit_front(deposit_with_tail(1).state(), s).connected_x, (19.0 + 2.0 * 3.5 / 3.75) * d,
              1e-9);
  // Thinned to three in four (e = 3 d/4): the tail counts, the front is half way past its end,
  // 39 d + 2 d (3/4 - 1/2) / (3/4) = 39.67 d.
  EXPECT_NEAR(deposit_front(deposit_with_tail(3).state(), s).connected_x, (39.0 + 2.0 * 0.25 / 0.75) * d,
              1e-9);
}

TEST(DepositFront, VolumeQuantilesFollowTheSphereCapLaw) {
  // One sphere: the share below x = c + s r is F(s) = (2 + 3 s - s^3)/4 (sphere_volume_split.hpp), so the
  // quantile q = F(s) lies at c + s r. The bisection stops at 1e-9 of the range (2 r).
  Grains one;
  one.add(0.05, 0.48 * d);
  for (double s : {-0.9, -0.3, 0.0, 0.4, 0.95}) {
    const double q = (2.0 + 3.0 * s - s * s * s) / 4.0;
    EXPECT_NEAR(volume_quantile_x(one.state(), q), 0.05 + s * r, 1e-11) << "s = " << s;
  }
  // A row of n equal touching spheres on [0, n d): the share below x = k d is k/n exactly for whole k, so
  // the 99 % and 99.9 % points of 1000 spheres are 990 d and 999 d.
  Grains row;
  for (int i = 0; i < 1000; ++i) row.add((i + 0.5) * d, 0.5 * d);
  auto s = slab();
  s.tank_length = 1.2;
  const auto f = deposit_front(row.state(), s);
  EXPECT_NEAR(f.x99, 990 * d, 1e-9);
  EXPECT_NEAR(f.x999, 999 * d, 1e-9);
  // A row of touching spheres in a one-d slab: e = (pi/6 d^3 per d) / (phi0 d) = d in every bin, the front
  // half way into the first empty bin after the row's end at 1000 d: 1000 d + d/2... interpolated to e = d/2
  // between the last full bin's centre (999 d) and the empty one's (1001 d): 1000 d.
  EXPECT_NEAR(f.connected_x, 1000 * d, 1e-9);
}

// --- rest criterion
// -----------------------------------------------------------------------------------------

RestSettings rest_settings() {
  RestSettings s;
  s.window_T = 1.0;
  s.front_tolerance = 2 * d;
  s.height_tolerance = d;
  s.speed_threshold = 0.02 * std::sqrt(9.81 * d);
  s.armed_after_T = 0.3;
  return s;
}

// A collapse as the series see it, every 0.05 T: the front runs out as 40 d (1 - exp(-T/0.8)) and the
// height falls from 60 d to 20 d, until the grains stop at T = 3.0; after that the vibrating deposit jitters
// (front +-0.4 d, height +-0.3 d) and `jump` adds the threshold front's 12 d jumps every other sample. The
// bulk speed decays as 20 exp(-(T - 0.2)) times the threshold until T = 3.5, then stays at 0.3 of it.
std::vector<RestSample> collapse_samples(double jump = 0.0) {
  std::vector<RestSample> out;
  const double v_threshold = rest_settings().speed_threshold;
  for (int i = 0; i <= 200; ++i) {
    const double T = 0.05 * i;
    const double Tm = std::min(T, 3.0);
    RestSample s;
    s.T = T;
    s.front = 40 * d * (1.0 - std::exp(-Tm / 0.8));
    s.height = 60 * d - 40 * d * (1.0 - std::exp(-Tm / 0.8));
    if (T <= 0.2)
      s.bulk_speed = 0.0;  // the column before the release: at rest, not armed
    else if (T < 3.5)
      s.bulk_speed = 20 * v_threshold * std::exp(-(T - 0.2));
    else
      s.bulk_speed = 0.3 * v_threshold;
    if (T >= 3.0) {
      const double sign = i % 2 ? 1.0 : -1.0;
      s.front += sign * 0.4 * d + (i % 2 ? jump : 0.0);
      s.height += sign * 0.3 * d;
    }
    out.push_back(s);
  }
  return out;
}

TEST(RestCriterion, FindsTheStopOfAVibratingDeposit) {
  RestDetector detector(rest_settings());
  double established_at = -1.0;
  for (const auto& s : collapse_samples()) {
    detector.add(s);
    if (detector.at_rest() && established_at < 0.0) established_at = s.T;
  }
  ASSERT_TRUE(detector.armed());
  ASSERT_TRUE(detector.at_rest());
  // The front is within one bin (2 d) of its final value once 40 d exp(-T/0.8) < ~1.6 d, i.e. from
  // T ~ 2.6, and the bulk speed falls below the threshold from T = 0.2 + ln 20 = 3.2 (the speed dominates):
  // T_stop is the first sample after it, within one sample spacing, and the criterion is first met one
  // window later.
  EXPECT_NEAR(detector.T_stop(), 3.2, 0.05 + 1e-9);
  EXPECT_EQ(detector.first_T_stop(), detector.T_stop());
  EXPECT_NEAR(established_at, detector.T_stop() + 1.0, 0.05 + 1e-9);
}

TEST(RestCriterion, TheThresholdFrontsJumpsWouldNeverStop) {
  RestDetector detector(rest_settings());
  for (const auto& s : collapse_samples(12 * d)) detector.add(s);
  EXPECT_TRUE(detector.armed());
  EXPECT_FALSE(detector.at_rest());
  EXPECT_EQ(detector.first_T_stop(), -1.0);
}

TEST(RestCriterion, TheColumnBeforeTheReleaseAndACreepingFrontAreNotAtRest) {
  RestDetector before(rest_settings());
  for (int i = 0; i <= 40; ++i) before.add({0.05 * i, 10 * d, 60 * d, 0.0});  // never moved: not armed
  EXPECT_FALSE(before.armed());
  EXPECT_FALSE(before.at_rest());
  // Slow but steady: the front creeps 1 bin per 0.5 T below the speed threshold: no window of 1 T holds.
  RestDetector creep(rest_settings());
  creep.add({0.5, 0.0, 60 * d, 10.0});  // arms
  for (int i = 0; i <= 100; ++i) creep.add({0.5 + 0.05 * i, 4 * d * 0.05 * i, 60 * d, 0.0});
  EXPECT_TRUE(creep.armed());
  EXPECT_FALSE(creep.at_rest());
  // A fast sample ends a rest window: the deposit at rest, then a burst of speed at T = 5.
  RestDetector burst(rest_settings());
  burst.add({0.5, 0.0, 60 * d, 10.0});
  for (int i = 0; i <= 120; ++i) {
    const double T = 0.6 + 0.05 * i;
    burst.add({T, 30 * d, 20 * d, std::abs(T - 5.0) < 1e-9 ? 10.0 : 0.0});
    if (std::abs(T - 5.5) < 1e-9) {
      EXPECT_FALSE(burst.at_rest());
    }
  }
  EXPECT_TRUE(burst.at_rest());
  EXPECT_NEAR(burst.first_T_stop(), 0.6, 1e-9);
  EXPECT_NEAR(burst.T_stop(), 5.05, 1e-9);
}

TEST(RestCriterion, BulkSpeedIsTheMassWeightedMeanSpeed) {
  Grains g;
  g.add(0.01, r, 0.3);
  g.add(0.02, r, 0.0);
  g.add(0.03, r, -0.6);
  EXPECT_NEAR(bulk_speed(g.state()), 0.3, 1e-15);  // (0.3 + 0 + 0.6) / 3, equal masses
}

}  // namespace
}  // namespace grainflow::collapse
