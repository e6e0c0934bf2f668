// Paper §4.2: one glass grain (r = 0.1 mm, rho = 2500) released at rest 1 mm above 4 mm of still water in a
// 4 x 4 x 8 mm box (air rho = 1, mu = 1e-5; water rho = 1000, mu = 1e-3), against the single-sphere ODE with
// the same drag law at alpha_f = 1 and against Stokes' solution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "coupling_test_util.hpp"

namespace grainflow::coupling {
namespace {

constexpr double kBox = 0.004, kHeight = 0.008, kDepth = 0.004, kRadius = 1e-4, kRelease = 0.001;
constexpr double kRhoP = 2500.0, kG = 9.81;
const fluid::Phase kWater{1000.0, 1e-3}, kAir{1.0, 1e-5};

struct Trajectory {
  std::vector<double> t, z, vz;
  std::vector<double> alpha;  // void fraction at the grain (coupled run only)
  // Mean of vz over the part of the fall where z lies in [lo, hi].
  double mean_vz(double lo, double hi) const { return mean_of(vz, lo, hi); }
  double mean_of(const std::vector<double>& f, double lo, double hi) const {
    double s = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < z.size(); ++i)
      if (z[i] >= lo && z[i] <= hi) {
        s += f[i];
        ++n;
      }
    return n ? s / n : NAN;
  }
  // vz where the trajectory first crosses height h (linear interpolation).
  double vz_at(double h) const {
    for (std::size_t i = 1; i < z.size(); ++i)
      if (z[i - 1] >= h && z[i] < h) {
        const double f = (z[i - 1] - h) / (z[i - 1] - z[i]);
        return vz[i - 1] + f * (vz[i] - vz[i - 1]);
      }
    return NAN;
  }
};

// The coupled run with cubic cells of size h and the drag law `model`.
Trajectory coupled_fall(double h, DragModel model) {
  dem::ParticleStore grains;
  grains.add(0, {0.5 * kBox, 0.5 * kBox, kDepth + kRelease}, kRadius, kRhoP);
  const dem::MaterialSet mats = test::glass_set();
  dem::EngineConfig ecfg = test::box_engine(kBox, kBox, kHeight, false, 1.0, kG);
  ecfg.dt = 0.125 * dem::rayleigh_time(kRadius, mats.grains[0]);
  dem::Engine engine(ecfg, mats, grains);

  fluid::Boundaries bc = fluid::Boundaries::closed_box();
  bc.at(2, 1).kind = fluid::BcKind::kOpen;
  fluid::FluidSolver water(test::box_fluid(kBox, kBox, kHeight, h, bc, kWater, kAir, kG));
  water.set_alpha1_indicator([](double, double, double z) { return z < kDepth; });
  water.set_hydrostatic_pressure();
  CouplingConfig cfg;
  cfg.drag_model = model;
  CfdDemCoupling coupling(engine, water, cfg);

  Trajectory tr;
  while (coupling.time() < 0.3) {
    coupling.step();
    const auto& p = engine.particles();
    tr.t.push_back(coupling.time());
    tr.z.push_back(p.z[0]);
    tr.vz.push_back(p.vz[0]);
    tr.alpha.push_back(coupling.void_fraction_at_grain(0));
    if (p.z[0] < std::max(1.5 * h, 0.001)) break;  // stop before the floor's influence
  }
  return tr;
}

// The single-sphere ODE: m dv/dt = -(m - rho_f V) g + beta(|v|) (-v), phase of the centre, alpha_f = 1 (RK4).
Trajectory ode_fall(DragModel model) {
  const double d = 2.0 * kRadius, V = M_PI * d * d * d / 6.0, m = kRhoP * V;
  auto accel = [&](double z, double v) {
    const fluid::Phase& ph = z < kDepth ? kWater : kAir;
    const double beta = drag_coefficient(model, d, ph.rho, ph.mu, 1.0, std::fabs(v)).beta;
    return (-(m - ph.rho * V) * kG - beta * v) / m;
  };
  Trajectory tr;
  double z = kDepth + kRelease, v = 0.0, t = 0.0;
  const double dt = 1e-6;
  while (z > 0.001 && t < 0.5) {
    const double k1v = accel(z, v), k1z = v;
    const double k2v = accel(z + 0.5 * dt * k1z, v + 0.5 * dt * k1v), k2z = v + 0.5 * dt * k1v;
    const double k3v = accel(z + 0.5 * dt * k2z, v + 0.5 * dt * k2v), k3z = v + 0.5 * dt * k2v;
    const double k4v = accel(z + dt * k3z, v + dt * k3v), k4z = v + dt * k3v;
    v += dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    z += dt / 6.0 * (k1z + 2 * k2z + 2 * k3z + k4z);
    t += dt;
    tr.t.push_back(t);
    tr.z.push_back(z);
    tr.vz.push_back(v);
  }
  return tr;
}

// at_grain: the terminal-velocity reference is the law at the void fraction the grain sees in the water
// window (its own volume in its cells) instead of alpha_f = 1.
void check_fall(double cells_per_d, double tol_terminal, const char* tol_source,
                DragModel model = DragModel::di_felice, bool at_grain = false) {
  const double d = 2.0 * kRadius, h = cells_per_d * d;
  const Trajectory sim = coupled_fall(h, model), ode = ode_fall(model);
  const double vt = -test::terminal_velocity(d, kRhoP, kWater.rho, kWater.mu, kG, model);
  const double stokes = -(kRhoP - kWater.rho) * kG * d * d / (18.0 * kWater.mu);
  std::printf("cells %.1f d: terminal velocity ODE (%s, alpha_f = 1) %.5f m/s, Stokes %.5f m/s (Re %.2f)\n",
              cells_per_d, std::string(drag_model_name(model)).c_str(), vt, stokes,
              kWater.rho * std::fabs(vt) * d / kWater.mu);
  // Terminal window: 1.5 mm below the surface (about 2 relaxation lengths v_entry tau_p past the entry) and
  // at least 2 cells above the floor.
  const double lo = std::max(2.0 * h, 0.0015), hi = kDepth - 0.0015;
  const double v_sim = sim.mean_vz(lo, hi), v_ode = ode.mean_vz(lo, hi);
  std::printf("  window z in [%.2f, %.2f] mm: ODE mean vz %.5f (terminal %.5f)\n", 1e3 * lo, 1e3 * hi, v_ode,
              vt);
  double reference = vt;
  if (at_grain) {
    const double alpha = sim.mean_of(sim.alpha, lo, hi);
    reference = -test::terminal_velocity(d, kRhoP, kWater.rho, kWater.mu, kG, model, alpha);
    std::printf(
        "  mean alpha_f at the grain in the window %.5f: terminal velocity of the law there %.5f m/s\n",
        alpha, reference);
    test::report("terminal velocity in water vs alpha_f = 1", vt, v_sim, 0.0, "information only");
  }
  EXPECT_LT(test::report("terminal velocity in water", reference, v_sim, tol_terminal, tol_source),
            tol_terminal);
  // Fall through air down to half a cell above the surface (where the interpolated alpha_1 starts to rise):
  // free fall with air drag ~1e-3 of the weight, grid independent; 1% for the DEM/CFD time stepping.
  const double probe = kDepth + 0.5 * h;
  const double entry_sim = sim.vz_at(probe), entry_ode = ode.vz_at(probe);
  EXPECT_LT(test::report("speed half a cell above the surface", entry_ode, entry_sim, 0.01,
                         "free fall with air drag, same law"),
            0.01);
  // The grain slows on entering the water: its speed 1 mm below the surface is less than half its entry
  // speed.
  const double below = sim.vz_at(kDepth - 0.001);
  std::printf("  vz half a cell above the surface %.4f m/s, 1 mm below it %.4f m/s (ODE %.4f)\n", entry_sim,
              below, ode.vz_at(kDepth - 0.001));
  EXPECT_LT(std::fabs(below), 0.5 * std::fabs(entry_sim));
}

// Paper resolution, 2.5 d cells: the flow the grain drives in its own cell (of order (d/h) v_t) reduces the
// slip, so the grain falls faster than the unbounded-fluid ODE; 10% is the acceptance criterion.
TEST(CouplingSettling, PaperCellsTwoAndAHalfDiameters) {
  check_fall(2.5, 0.10, "(d/h) v_t self-induced flow");
}

// Cells of 5 d: the self-induced flow is diluted over an 8x larger cell volume: 3%.
TEST(CouplingSettling, CoarseCellsFiveDiameters) {
  check_fall(5.0, 0.03, "cells >= 5 d");
}

// Beetstra, van der Hoef & Kuipers (2007), the same two cases with the same bounds: the coupled grain against
// the single-sphere ODE of the same law. The bounds are the discretisation's (the flow the grain drives in
// its own cell), not the law's.
//
// Unlike Di Felice's alpha_f^(2 - chi), the law's dilute term alpha_f^2 (1 + 1.5 sqrt(phi)) + 10 phi /
// alpha_f^2 is steep at phi -> 0, so the grain's own volume in its cells matters: the void fraction at the
// grain (kernel average) is 0.9924 with cells of 2.5 d and 0.99905 with 5 d, which raises its Stokes drag by
// 19% and 5.4% (Di Felice: 2.1% and 0.3%) and lowers the law's terminal velocity by 10% and 3.1%. The
// reference is therefore the law at the void fraction the grain sees (the alpha_f = 1 comparison is printed);
// the coupled scheme, not the law, is under test here.
TEST(CouplingSettling, BeetstraPaperCellsTwoAndAHalfDiameters) {
  check_fall(2.5, 0.10, "(d/h) v_t self-induced flow", DragModel::beetstra, true);
}

TEST(CouplingSettling, BeetstraCoarseCellsFiveDiameters) {
  check_fall(5.0, 0.03, "cells >= 5 d", DragModel::beetstra, true);
}

// The single-sphere limit (phi -> 0) of each law against the standard drag curve of Schiller & Naumann
// (1933), C_d = 24/Re (1 + 0.15 Re^0.687), for the paper's grain (Re ~ 4.6). The tolerance is each law's own
// deviation from that curve, computed from the formulas: Di Felice's Dallavalle C_d = (0.63 + 4.8/sqrt(Re))^2
// gives a terminal velocity 7.8% below it; Beetstra's F(0, Re) = 1 + 0.413 Re/24 (1 + 8.4 Re^-0.343) /
// (1 + Re^-0.5) lies 7.4% below 1 + 0.15 Re^0.687 at Re = 4, so its terminal velocity is 6.5% above (phi -> 0
// is outside the law's fitted range 0.1 <= phi <= 0.6, Beetstra et al. 2007).
TEST(CouplingSettling, SingleSphereLimitAgainstStandardDrag) {
  const double d = 2.0 * kRadius, V = M_PI * d * d * d / 6.0;
  const double weight = (kRhoP - kWater.rho) * V * kG;
  double lo = 0.0, hi = 10.0;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    const double re = kWater.rho * v * d / kWater.mu;
    (3.0 * M_PI * kWater.mu * d * v * (1.0 + 0.15 * std::pow(re, 0.687)) > weight ? hi : lo) = v;
  }
  const double v_sn = 0.5 * (lo + hi);
  const double v_df = test::terminal_velocity(d, kRhoP, kWater.rho, kWater.mu, kG, DragModel::di_felice);
  const double v_b = test::terminal_velocity(d, kRhoP, kWater.rho, kWater.mu, kG, DragModel::beetstra);
  std::printf("Schiller-Naumann terminal velocity %.5f m/s (Re %.2f)\n", v_sn,
              kWater.rho * v_sn * d / kWater.mu);
  EXPECT_LT(test::report("Di Felice single sphere vs Schiller-Naumann", v_sn, v_df, 0.08,
                         "Dallavalle C_d: -7.8% at Re 4.6 (formula)"),
            0.08);
  EXPECT_LT(test::report("Beetstra single sphere vs Schiller-Naumann", v_sn, v_b, 0.07,
                         "Beetstra F(0, Re): +6.5% at Re 4.6 (formula)"),
            0.07);
}

}  // namespace
}  // namespace grainflow::coupling
