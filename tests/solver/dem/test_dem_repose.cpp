// The angle of repose of the glass beads against the sliding friction mu and the rolling friction mu_r: the
// calibration test for mu_r (the paper measured a friction angle of 22 deg for its beads).
//
// Method (the "ledge" or retaining-wall test of DEM calibration): a column packed behind the gate in a
// periodic slab drains through the gate as it is lifted slowly, so that the grains leave the column
// quasi-statically; once everything is at rest, the free surface that remains against the end wall
// x = 0 stands at the angle of repose. It is the least-squares slope of the surface height h(x) (highest
// grain top per bin of width d) over the part of that slope between 20 % and 80 % of its height at the
// wall, away from the wall's ordered layers (x >= 2 d).
//
// The CI build runs a small column with mu_r = 0 and mu_r = 0.2; the `slow` build sweeps mu_r over
// 0 ... 0.3 on a larger column and prints the calibration table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/packing.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

#ifdef GRAINFLOW_DEM_SLOW
constexpr double kColumnD = 28.0;  // l0 = h0 = 28 d (~3600 grains in a 4 d slab)
constexpr double kSlabD = 4.0;
#define DEM_REPOSE_SUITE DemReposeSlow
#else
constexpr double kColumnD = 12.0;  // l0 = h0 = 12 d (~500 grains in a 3 d slab)
constexpr double kSlabD = 3.0;
#define DEM_REPOSE_SUITE DemRepose
#endif

struct Repose {
  double angle_deg = 0.0;    // of the slope left against the end wall
  double wall_height = 0.0;  // h at the wall (m)
  double runout = 0.0;       // furthest grain top from the end wall (m)
  double rest_time = 0.0;    // s of simulated time to rest
  double max_speed = 0.0;    // at the end (m/s)
  std::size_t grains = 0;
  std::size_t fitted_bins = 0;
};

// Highest grain top per bin of width `bin` from x = 0.
std::vector<double> surface_profile(const ParticleStore& p, double bin, std::size_t bins) {
  std::vector<double> top(bins, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto b = static_cast<long>(std::floor(p.x[i] / bin));
    if (b < 0 || b >= static_cast<long>(bins)) continue;
    top[static_cast<std::size_t>(b)] = std::max(top[static_cast<std::size_t>(b)], p.z[i] + p.radius[i]);
  }
  return top;
}

// The largest grain speed among the grains with x < x_max (m/s).
double slope_max_speed(const ParticleStore& p, double x_max) {
  double v2 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] < x_max) v2 = std::max(v2, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  return std::sqrt(v2);
}

Repose ledge_repose(double mu, double mu_r) {
  const double d = 2e-3;  // coarse glass beads (the angle of cohesionless grains does not depend on d)
  PackingConfig c;
  c.column_length = kColumnD * d;
  c.column_height = kColumnD * d;
  c.width = kSlabD * d;
  c.diameter = d;
  c.phi_target = 0.61;
  c.grain = glass();
  c.wall = glass();
  c.grain_grain = Interaction{0.9, mu, mu_r};
  c.grain_wall = Interaction{0.9, mu, mu_r};
  c.dt = 0.2 * rayleigh_time(0.5 * d, glass());
  c.skin = 0.25 * d;
  c.gate_thickness = d;
  c.strips = 1;
  c.threads = 2;
  const PackingResult packed = pack_column(c);
  // Settled in energy (the packer's KE / (N m g d) < 1e-5); its extra max-speed check is not asked for:
  // without rolling resistance a surface grain can creep on at a fraction of a mm/s.
  EXPECT_LT(packed.final_kinetic_ratio, 1e-5);

  EngineConfig e = packing_engine_config(c);
  e.tank.length = c.column_length + c.gate_thickness + 4.0 * c.column_height;  // room for the heap outside
  // Lifted at 0.05 m/s: the opening grows by d in 0.04 s, slower than a grain falls through it
  // (sqrt(d / g) = 0.014 s), so the column drains grain by grain instead of collapsing.
  e.gate = GateConfig{GateMode::lifting, c.column_length, c.gate_thickness, 0.05, 0.0};
  Engine engine(e, packing_materials(c, false), packed.particles);
  const double lift_time = 1.2 * e.tank.height / 0.05;  // the gate's edge above everything
  const auto chunk = static_cast<std::uint64_t>(0.01 / e.dt);
  bool rest = false;
  while (!rest && engine.time() < lift_time + 2.0) {
    engine.run(chunk);
    // At rest: the gate above the column and every grain of the measured slope (x < l0) slower than
    // 2 mm/s. Not the whole tank: without rolling resistance a grain that rolled clear of the heap rolls
    // on along the floor for ever.
    rest =
        engine.time() > c.column_height / 0.05 && slope_max_speed(engine.particles(), c.column_length) < 2e-3;
  }
  EXPECT_TRUE(rest) << "not at rest after " << engine.time() << " s";

  Repose r;
  r.grains = engine.particles().size();
  r.rest_time = engine.time();
  r.max_speed = slope_max_speed(engine.particles(), c.column_length);
  const auto bins = static_cast<std::size_t>(std::floor(e.tank.length / d));
  const std::vector<double> h = surface_profile(engine.particles(), d, bins);
  r.wall_height = std::max(h[0], h[1]);
  for (std::size_t b = 0; b < bins; ++b)
    if (h[b] > 0.0) r.runout = (static_cast<double>(b) + 1.0) * d;
  // Least-squares line through the bins of the wall-side slope (from x >= 2 d to where h first falls
  // below 20 % of the wall height), keeping those between 20 % and 80 % of it.
  double sx = 0.0, sz = 0.0, sxx = 0.0, sxz = 0.0;
  for (std::size_t b = 2; b < bins && h[b] >= 0.2 * r.wall_height; ++b) {
    if (h[b] > 0.8 * r.wall_height) continue;
    const double x = (static_cast<double>(b) + 0.5) * d;
    sx += x, sz += h[b], sxx += x * x, sxz += x * h[b];
    ++r.fitted_bins;
  }
  const double n = static_cast<double>(r.fitted_bins);
  const double slope = (n * sxz - sx * sz) / (n * sxx - sx * sx);
  r.angle_deg = std::atan(-slope) * 180.0 / std::numbers::pi;
  return r;
}

void print(double mu, double mu_r, const Repose& r) {
  std::printf(
      "repose: mu %.2f mu_r %.2f: angle %.1f deg (%zu bins), wall height %.1f d, runout %.1f d, %zu grains, "
      "at rest at %.2f s (max speed %.1e m/s)\n",
      mu, mu_r, r.angle_deg, r.fitted_bins, r.wall_height / 2e-3, r.runout / 2e-3, r.grains, r.rest_time,
      r.max_speed);
}

}  // namespace

#ifndef GRAINFLOW_DEM_SLOW
TEST(DEM_REPOSE_SUITE, RollingResistanceRaisesTheAngleOfRepose) {
  const Repose free_rolling = ledge_repose(0.4, 0.0);
  print(0.4, 0.0, free_rolling);
  const Repose resisted = ledge_repose(0.4, 0.2);
  print(0.4, 0.2, resisted);
  // Enough of a slope to fit: at least 4 bins.
  ASSERT_GE(free_rolling.fitted_bins, 4u);
  ASSERT_GE(resisted.fitted_bins, 4u);
  // A heap stands against the wall: its slope is a real angle, not a flattened layer.
  EXPECT_GT(free_rolling.angle_deg, 5.0);
  EXPECT_LT(resisted.angle_deg, 60.0);
  // Rolling resistance raises the angle of repose (Zhou, Xu, Yu & Zulli 2001, Phys. Rev. E 64, 021301:
  // "increasing rolling friction coefficient or sliding friction coefficient increases the angle of
  // repose"): by more than the ~1 deg scatter of this bin fit.
  EXPECT_GT(resisted.angle_deg, free_rolling.angle_deg + 2.0);
}
#else
TEST(DEM_REPOSE_SUITE, CalibrationTableOfTheAngleOfRepose) {
  const double mu = 0.4;
  double previous = 0.0;
  for (double mu_r : {0.0, 0.05, 0.1, 0.2, 0.3}) {
    const Repose r = ledge_repose(mu, mu_r);
    print(mu, mu_r, r);
    ASSERT_GE(r.fitted_bins, 4u);
    // Non-decreasing with mu_r within the ~1 deg scatter of the fit (Zhou et al. 2001, Phys. Rev. E 64).
    EXPECT_GT(r.angle_deg, previous - 1.0) << "mu_r " << mu_r;
    previous = r.angle_deg;
  }
}
#endif
