// Verification: head-on Hertz impacts, sphere-sphere and sphere-wall, against Hertz theory (e = 1) and a
// converged ODE integration of the same LIGGGHTS force law (e < 1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dem_test_util.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

constexpr double kR = 4e-4;  // grain radius (d = 0.8 mm)
constexpr double kV = 1.0;   // impact (relative) speed, m/s

struct ImpactResult {
  double duration = 0.0;  // s
  double peak_force = 0.0;
  double rebound_ratio = 0.0;  // |v_out / v_in| (normal)
};

// Reduced quantities of a head-on impact.
struct Reduced {
  double m_eff, r_eff, y_eff, gn_coef;
};

Reduced reduced(bool wall, double e) {
  const MaterialSet set = glass_set(e, 0.0, 0.0);
  const PairTable table(set);
  const double m = 2500.0 * 4.0 / 3.0 * M_PI * kR * kR * kR;
  const PairConstants& pc = wall ? table.wall(0) : table.grain(0, 0);
  return wall ? Reduced{m, kR, pc.y_eff, pc.law[HertzNormal::kGn]}
              : Reduced{0.5 * m, 0.5 * kR, pc.y_eff, pc.law[HertzNormal::kGn]};
}

// Hertz (1882): t_c = 2.87 (m*^2 / (R* Y*^2 v))^(1/5); F_max = 4/3 Y* sqrt(R*) d_max^(3/2),
// d_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5).
double hertz_duration(const Reduced& r, double v) {
  return 2.87 * std::pow(r.m_eff * r.m_eff / (r.r_eff * r.y_eff * r.y_eff * v), 0.2);
}
double hertz_peak_force(const Reduced& r, double v) {
  const double dmax = std::pow(15.0 * r.m_eff * v * v / (16.0 * r.y_eff * std::sqrt(r.r_eff)), 0.4);
  return 4.0 / 3.0 * r.y_eff * std::sqrt(r.r_eff) * std::pow(dmax, 1.5);
}

// RK4 of m* d'' = -(kn d + gamma_n d'), kn = 4/3 Y* sqrt(R* d), gamma_n = gn_coef sqrt(sqrt(R* d) m*),
// from d = 0, d' = v until d returns to 0 (the contact ends at geometric separation: the law allows a tensile
// force at the end, as LIGGGHTS with limitForce off). Step h = t_c / 2e5: converged to < 1e-8.
ImpactResult ode_impact(const Reduced& r, double v) {
  auto force = [&r](double d, double dd) {
    if (d <= 0.0) return 0.0;
    const double s = std::sqrt(r.r_eff * d);
    return 4.0 / 3.0 * r.y_eff * s * d + r.gn_coef * std::sqrt(s * r.m_eff) * dd;
  };
  const double h = hertz_duration(r, v) / 2e5;
  double d = 0.0, dd = v, t = 0.0, peak = 0.0;
  while (true) {
    auto acc = [&](double x, double xd) { return -force(x, xd) / r.m_eff; };
    const double k1x = dd, k1v = acc(d, dd);
    const double k2x = dd + 0.5 * h * k1v, k2v = acc(d + 0.5 * h * k1x, dd + 0.5 * h * k1v);
    const double k3x = dd + 0.5 * h * k2v, k3v = acc(d + 0.5 * h * k2x, dd + 0.5 * h * k2v);
    const double k4x = dd + h * k3v, k4v = acc(d + h * k3x, dd + h * k3v);
    const double dn = d + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double ddn = dd + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (dn <= 0.0 && t > 0.0) {
      const double frac = d / (d - dn);  // linear interpolation of the zero crossing
      return {t + frac * h, peak, std::fabs(dd + frac * (ddn - dd)) / v};
    }
    d = dn;
    dd = ddn;
    t += h;
    peak = std::max(peak, force(d, dd));
  }
}

// DEM run: two grains approaching at +-v/2 (or one grain onto the floor at v), dt = t_c/4000.
ImpactResult dem_impact(bool wall, double e, double v) {
  const Reduced red = reduced(wall, e);
  const double dt = hertz_duration(red, v) / 4000.0;
  EngineConfig cfg = free_space(dt);
  ParticleStore p;
  const double gap = 0.2 * kR;
  if (wall) {
    p.add(0, {0.025, 0.025, kR + gap}, kR, 2500.0);
    p.set_velocity(0, {0.0, 0.0, -v});
  } else {
    p.add(0, {0.025 - kR - 0.5 * gap, 0.025, 0.025}, kR, 2500.0);
    p.add(1, {0.025 + kR + 0.5 * gap, 0.025, 0.025}, kR, 2500.0);
    p.set_velocity(0, {0.5 * v, 0.0, 0.0});
    p.set_velocity(1, {-0.5 * v, 0.0, 0.0});
  }
  Engine eng(cfg, glass_set(e, 0.0, 0.0), std::move(p));
  ImpactResult res;
  std::size_t contact_steps = 0;
  bool started = false;
  for (int s = 0; s < 40000; ++s) {
    eng.step();
    const ParticleStore& q = eng.particles();
    const double overlap = wall ? kR - q.z[0] : 2 * kR - std::fabs(q.x[q.slot_of(1)] - q.x[q.slot_of(0)]);
    if (overlap > 0.0) {
      started = true;
      ++contact_steps;
      const std::size_t a = q.slot_of(0);
      res.peak_force = std::max(res.peak_force, std::fabs(wall ? q.fz[a] : q.fx[a]));
    } else if (started) {
      break;
    }
  }
  const ParticleStore& q = eng.particles();
  const double vout = wall ? q.vz[0] : q.vx[q.slot_of(1)] - q.vx[q.slot_of(0)];
  res.duration = static_cast<double>(contact_steps) * dt;
  res.rebound_ratio = std::fabs(vout) / v;
  return res;
}

}  // namespace

class HertzElastic : public ::testing::TestWithParam<bool> {};

TEST_P(HertzElastic, DurationAndPeakForceMatchHertz) {
  const bool wall = GetParam();
  const Reduced red = reduced(wall, 1.0);
  const ImpactResult r = dem_impact(wall, 1.0, kV);
  const std::string tag = wall ? "sphere-wall e=1 " : "sphere-sphere e=1 ";
  // tolerance 2%: the DEM acceptance criterion against Hertz (1882) (the duration constant 2.87 is itself
  // within 0.1% of the exact 2.868)
  EXPECT_LT(report(tag + "contact duration (s)", hertz_duration(red, kV), r.duration, 0.02, "Hertz 1882"),
            0.02);
  EXPECT_LT(report(tag + "peak force (N)", hertz_peak_force(red, kV), r.peak_force, 0.02, "Hertz 1882"),
            0.02);
  // e = 1: no damping, the rebound is elastic (energy conserved by velocity Verlet to O(dt^2))
  EXPECT_LT(report(tag + "rebound ratio", 1.0, r.rebound_ratio, 1e-3, "energy conservation"), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Dem, HertzElastic, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "SphereWall" : "SphereSphere"; });

struct DampedCase {
  bool wall;
  double e;
};

class HertzDamped : public ::testing::TestWithParam<DampedCase> {};

TEST_P(HertzDamped, MatchesConvergedOde) {
  const auto [wall, e] = GetParam();
  const Reduced red = reduced(wall, e);
  const ImpactResult ode = ode_impact(red, kV);
  const ImpactResult dem = dem_impact(wall, e, kV);
  char tag[64];
  std::snprintf(tag, sizeof tag, "%s e=%.1f ", wall ? "sphere-wall" : "sphere-sphere", e);
  const std::string t = tag;
  // tolerance 1% vs a converged RK4 integration of the same force law: the DEM acceptance criterion
  EXPECT_LT(report(t + "rebound ratio", ode.rebound_ratio, dem.rebound_ratio, 0.01, "converged ODE"), 0.01);
  EXPECT_LT(report(t + "contact duration (s)", ode.duration, dem.duration, 0.01, "converged ODE"), 0.01);
  EXPECT_LT(report(t + "peak force (N)", ode.peak_force, dem.peak_force, 0.01, "converged ODE"), 0.01);
  // Documented, not asserted: with tensile force allowed at the end of the contact (LIGGGHTS limitForce off)
  // the rebound ratio of this Hertz + Tsuji-damping law is close to, but not exactly, the input e.
  std::printf("%s rebound ratio vs input e: %.4f vs %.4f (%.2f%%)\n", tag, dem.rebound_ratio, e,
              100.0 * (dem.rebound_ratio - e) / e);
}

INSTANTIATE_TEST_SUITE_P(Dem, HertzDamped,
                         ::testing::Values(DampedCase{false, 0.3}, DampedCase{false, 0.6},
                                           DampedCase{false, 0.9}, DampedCase{true, 0.3},
                                           DampedCase{true, 0.6}, DampedCase{true, 0.9}),
                         [](const auto& info) {
                           return std::string(info.param.wall ? "Wall" : "Pair") + "E" +
                                  std::to_string(static_cast<int>(info.param.e * 10));
                         });
