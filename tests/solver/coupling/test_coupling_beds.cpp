// Two verification cases of the CFD-DEM coupling, for each drag law, that test the drag law and the
// pressure-gradient force of model A through the coupled fluid, not against themselves:
//
// 1. Ergun packed bed. A random dense packing of equal spheres (d = 1 mm) fills a fully periodic box of
//    4^3 cells of 3 d; the grains are fixed (move_grains = false) and the flow is driven by a uniform imposed
//    pressure gradient G along x. At steady state the fluid's momentum balance (model A) is
//        alpha_f G = sum of the drag per volume,
//    and the bed as a whole (fluid + grains, the grains also feel -V_p G) carries G per volume, which is
//    what Ergun's correlation gives for the superficial velocity U = <alpha_f u_x>:
//        G = 150 mu (1-eps)^2 U / (eps^3 d^2) + 1.75 rho (1-eps) U^2 / (eps^3 d)      (Ergun 1952).
//    Di Felice's law in the model-A form reproduces Ergun only approximately: in the Stokes limit the ratio
//    is 17.28 eps^-1.7 / (150 (1 - eps)) (0.99 at eps = 0.37, 0.96 at 0.38, 0.91 at 0.40), and over
//    Re_p = 1..50 the homogeneous model lies 0-7% below Ergun at eps = 0.37-0.38. So the bed is packed as
//    densely as the growth algorithm allows (phi = 0.625, eps = 0.375, inside the acceptance range [0.37,
//    0.41]) and the test prints two comparisons per velocity: G against Ergun(U) (the 10% acceptance
//    criterion, asserted), and U against the homogeneous Di Felice bed at the same G (the discretisation
//    error alone: cell-to-cell alpha_f and the non-linear alpha_f^(2-chi); printed only). Re_p = rho U d / mu
//    = 0.1, 1, 10, 50.
//
// 2. Hindered settling. A suspension of grains (d = 1 mm, rho_p = 2500) in a viscous fluid (rho_f = 1000,
//    mu = 0.5 Pa s: Re_p ~ 3e-3) in a box periodic in x and y with a floor and a closed lid (zero net volume
//    flux through every horizontal plane), at solid fractions 0.05, 0.1, 0.2 and 0.3. The mean grain
//    velocity in the middle half of the suspension, after the transient, is compared with the exact
//    equilibrium of the model (derivation below), and the Richardson–Zaki exponent n (v = v_t0 eps^n) fitted
//    to the simulated velocities is compared with the one fitted to the reference (n = chi + 1 = 4.7 in the
//    Stokes limit).
//
//    Reference (model A, homogeneous suspension, steady, z up, g > 0, n_p = (1 - eps)/V grains per volume,
//    F the drag on one grain, P' = dP/dz):
//      grain:   0 = -rho_p V g - V P' + F
//      fluid:   0 = -eps P' - eps rho_f g - n_p F          (the fluid feels minus the drag)
//    Eliminating F: P' = -(eps rho_f + (1 - eps) rho_p) g, the suspension's hydrostatic gradient, so
//      F = V g (rho_p - eps rho_f - (1 - eps) rho_p) = eps (rho_p - rho_f) V g:
//    the drag carries eps times the buoyant weight (the rest is held by the extra buoyancy of the
//    suspension's pressure gradient; adding eq. 8's buoyancy on top would double count it). With F =
//    beta(eps, w) w (Di Felice, Re_p = eps rho_f w d / mu), w = u_f - v_p the interstitial slip, solve for w;
//    zero volume flux, eps u_f + (1 - eps) v_p = 0, gives v_p = -eps w. In the Stokes limit beta = 2.88 pi mu
//    d eps^(1 - chi), so v_p / v_t0 = eps^(chi + 1) = eps^4.7 (v_t0: the single grain, eps = 1, same law).
//
//    The grains are placed at random without overlap, stratified so every CFD cell gets its share of the
//    centres (a well-mixed suspension): Poisson cell-to-cell noise at phi = 0.05 (2.6 grains per cell)
//    would drive a mixture convection of the cells that the homogeneous reference does not contain. The
//    fluid is made viscous so that the particle relaxation time tau_p = rho_p d^2 / (18 mu) is ~110 DEM
//    steps: the transient (20 tau_p; the mean over [10, 20] tau_p is printed to show it is over) and the
//    measurement window [20, 40] tau_p cost ~4500 DEM steps. The grains move ~0.02 d in that time, so the
//    settling front and the sediment stay in the floor and lid cell layers, outside the middle half.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "bed_test_util.hpp"
#include "coupling_test_util.hpp"
#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::coupling {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kD = 1e-3;  // grain diameter [m]
constexpr double kRhoP = 2500.0;

double sphere_volume(double d) {
  return kPi * d * d * d / 6.0;
}

dem::ParticleStore grains_at(const std::vector<dem::Vec3>& centres, double d) {
  dem::ParticleStore p;
  for (std::size_t i = 0; i < centres.size(); ++i)
    p.add(static_cast<std::uint32_t>(i), centres[i], 0.5 * d, kRhoP);
  return p;
}

// ---- 1. Ergun --------------------------------------------------------------------------------------------

const fluid::Phase kBedFluid{1000.0, 1e-3};  // water
constexpr int kBedCells = 4;                 // cells per direction
constexpr double kBedCell = 3.0 * kD;        // cell size: 3 d (the unresolved minimum)
constexpr double kBedSide = kBedCells * kBedCell;
constexpr double kBedPhi = 0.625;  // aimed solid fraction; eps = 0.375

double ergun(double eps, double u, const fluid::Phase& f, double d) {
  return 150.0 * f.mu * (1 - eps) * (1 - eps) * u / (eps * eps * eps * d * d) +
         1.75 * f.rho * (1 - eps) * u * u / (eps * eps * eps * d);
}

// Homogeneous model-A bed of the law `m`: alpha_f G = n_p beta(w) w with w = U / eps, n_p = (1 - eps) / V_p.
double homogeneous_bed(double eps, double u, const fluid::Phase& f, double d, DragModel m) {
  const double w = u / eps;
  return (1 - eps) / sphere_volume(d) * drag_coefficient(m, d, f.rho, f.mu, eps, w).beta * w / eps;
}

// U of the homogeneous model at pressure gradient g (bisection; the bed law is increasing in U).
double homogeneous_bed_velocity(double eps, double g, const fluid::Phase& f, double d, DragModel m) {
  double lo = 0.0, hi = 10.0;
  for (int it = 0; it < 200; ++it) {
    const double u = 0.5 * (lo + hi);
    (homogeneous_bed(eps, u, f, d, m) > g ? hi : lo) = u;
  }
  return 0.5 * (lo + hi);
}

struct BedResult {
  double u = 0.0;            // superficial velocity <alpha_f u_x> at the end [m/s]
  double last_change = 0.0;  // |dU| / U over the last step
  int steps = 0;
  double alpha_lo = 1.0, alpha_hi = 0.0;
};

const test::PeriodicPacking& bed_packing() {
  static const test::PeriodicPacking pack = test::pack_periodic_cube(kBedSide, kD, kBedPhi, 7);
  return pack;
}

BedResult run_bed(double g, DragModel model) {
  const test::PeriodicPacking& pack = bed_packing();
  const dem::MaterialSet mats = test::glass_set();
  dem::EngineConfig ecfg = test::box_engine(kBedSide, kBedSide, kBedSide, true, 1.0, 0.0);
  ecfg.dt = 0.125 * dem::rayleigh_time(0.5 * kD, mats.grains[0]);
  dem::Engine engine(ecfg, mats, grains_at(pack.centres, kD));

  fluid::Boundaries bc;
  for (int d = 0; d < 3; ++d) bc.at(d, 0).kind = bc.at(d, 1).kind = fluid::BcKind::kPeriodic;
  fluid::FluidSolver fluid(
      test::box_fluid(kBedSide, kBedSide, kBedSide, kBedCell, bc, kBedFluid, kBedFluid, 0.0));
  fluid.set_alpha1([](double, double, double) { return 1.0; });

  CouplingConfig cfg;
  cfg.drag_model = model;
  cfg.move_grains = false;
  cfg.coupling_interval = 1e-3;  // ~2.5 fluid relaxation times rho eps / K at the lowest Re; Courant < 0.05
  cfg.imposed_pressure_gradient = {-g, 0.0, 0.0};  // pressure falls along +x: flow in +x
  CfdDemCoupling coupling(engine, fluid, cfg);

  BedResult r;
  for (double a : coupling.void_fraction()) {
    r.alpha_lo = std::min(r.alpha_lo, a);
    r.alpha_hi = std::max(r.alpha_hi, a);
  }
  const fluid::Grid& gr = fluid.grid();
  auto superficial = [&] {
    // Mean x flux per unit area over the x faces 0..nx-1 (face nx duplicates face 0).
    const fluid::Array3& phi = fluid.face_flux().comp[0];
    double s = 0.0;
    for (int k = 0; k < gr.n[2]; ++k)
      for (int j = 0; j < gr.n[1]; ++j)
        for (int i = 0; i < gr.n[0]; ++i) s += phi(i, j, k);
    return s / (gr.cells() * gr.face_area(0));
  };
  double prev = 0.0;
  // Steady when U changes by < 1e-9 relative in a step (the drag relaxes the flow in ~1e-3 s; 400 steps cap).
  for (r.steps = 1; r.steps <= 400; ++r.steps) {
    coupling.step();
    r.u = superficial();
    r.last_change = std::fabs(r.u - prev) / std::fabs(r.u);
    prev = r.u;
    if (r.steps > 10 && r.last_change < 1e-9) break;
  }
  return r;
}

TEST(CouplingBeds, PackingIsDenseAndHomogeneous) {
  const test::PeriodicPacking& pack = bed_packing();
  std::printf(
      "periodic packing: %zu grains, d = %.1f mm, box %.0f mm, solid fraction %.4f (eps %.4f), "
      "max overlap %.2e d, %ld sweeps\n",
      pack.centres.size(), 1e3 * kD, 1e3 * kBedSide, pack.solid_fraction, 1 - pack.solid_fraction,
      pack.max_overlap, pack.sweeps);
  EXPECT_TRUE(pack.converged);
  EXPECT_LT(pack.max_overlap, 2e-3);
  EXPECT_GE(1 - pack.solid_fraction, 0.37);
  EXPECT_LE(1 - pack.solid_fraction, 0.41);
  // Homogeneous: the solid fraction of each half of the box along each axis within 0.01 of the mean
  // (exact slab fractions; a random dense packing of ~2000 grains fluctuates by ~0.003).
  for (int axis = 0; axis < 3; ++axis) {
    double half = 0.0;
    for (const dem::Vec3& c : pack.centres) {
      const double x = axis == 0 ? c.x : axis == 1 ? c.y : c.z;
      const double f = mapping::sphere_fraction_between(x, 0.5 * kD, 0.0, 0.5 * kBedSide) +
                       mapping::sphere_fraction_between(x, 0.5 * kD, kBedSide, 1.5 * kBedSide) +
                       mapping::sphere_fraction_between(x, 0.5 * kD, -kBedSide, -0.5 * kBedSide);
      half += f * sphere_volume(kD);
    }
    const double phi_half = half / (0.5 * kBedSide * kBedSide * kBedSide);
    std::printf("  axis %d: solid fraction of the lower half %.4f\n", axis, phi_half);
    EXPECT_NEAR(phi_half, pack.solid_fraction, 0.01);
  }
}

TEST(CouplingBeds, ErgunPressureDropOverReynoldsSweep) {
  const double eps = 1 - bed_packing().solid_fraction;
  const double lo = 17.28 * std::pow(eps, -1.7) / (150.0 * (1 - eps));
  std::printf(
      "Ergun bed: eps = %.4f (measured from the positions), %d^3 cells of %.0f d; low-Re ratio "
      "Di Felice / Ergun at this eps = %.3f\n",
      eps, kBedCells, kBedCell / kD, lo);
  for (double re_target : {0.1, 1.0, 10.0, 50.0}) {
    const double u_target = re_target * kBedFluid.mu / (kBedFluid.rho * kD);
    const double g = ergun(eps, u_target, kBedFluid, kD);
    const BedResult r = run_bed(g, DragModel::di_felice);
    const double re = kBedFluid.rho * r.u * kD / kBedFluid.mu;
    std::printf(
        "Re_p = rho U d / mu = %.3g: G = %.5e Pa/m, U = %.5e m/s after %d steps (|dU|/U %.1e), cell "
        "alpha_f in [%.3f, %.3f]\n",
        re, g, r.u, r.steps, r.last_change, r.alpha_lo, r.alpha_hi);
    EXPECT_LT(r.last_change, 1e-6) << "not steady";
    char what[96];
    std::snprintf(what, sizeof what, "  Re %.3g: Ergun dP/L(U) vs imposed G", re);
    EXPECT_LT(
        test::report(what, ergun(eps, r.u, kBedFluid, kD), g, 0.10, "acceptance criterion: Ergun within 10%"),
        0.10);
    // Not asserted: the discretisation alone (cell-to-cell alpha_f and the non-linear alpha_f^(2-chi)).
    std::snprintf(what, sizeof what, "  Re %.3g: homogeneous Di Felice bed U vs simulated", re);
    test::report(what, homogeneous_bed_velocity(eps, g, kBedFluid, kD, DragModel::di_felice), r.u, 0.0,
                 "information only");
  }
}

// Beetstra et al. (2007) in the same bed. The law is not Ergun: its viscous limit is the Carman-Kozeny bed
// (10 phi / alpha_f^2 in F, 180 in place of Ergun's 150), which is what lattice-Boltzmann simulations of
// random arrays give ("markedly different from the Ergun equation", Beetstra et al. 2007; van der Hoef et al.
// 2005). The homogeneous law lies 20.6% / 18.7% / 10.4% / 6.5% above Ergun at eps = 0.375 and Re_p = 0.1 / 1
// / 10 / 50 (from the formulas). The bed is driven at the law's own gradient for each target Re_p and
// asserted against the homogeneous law within the 10% acceptance criterion (the discretisation's bound, as
// for Di Felice); the comparison with Ergun is printed with the law's expected deviation next to it.
TEST(CouplingBeds, BeetstraBedOverReynoldsSweep) {
  const double eps = 1 - bed_packing().solid_fraction;
  // Viscous limit of the law against Ergun: 18 F0 eps^2 / (150 phi) = 1.2 (Carman-Kozeny 180 / Ergun 150)
  // times 1 + eps^4 (1 + 1.5 sqrt(phi)) / (10 phi) (the dilute term, 0.7% here).
  const double viscous =
      homogeneous_bed(eps, 1e-9, kBedFluid, kD, DragModel::beetstra) / ergun(eps, 1e-9, kBedFluid, kD);
  EXPECT_LT(test::report("Beetstra / Ergun, viscous limit, vs Carman-Kozeny 180/150", 1.2, viscous, 0.01,
                         "Carman (1937) 180 vs Ergun (1952) 150; +0.7% dilute term"),
            0.01);
  for (double re_target : {0.1, 1.0, 10.0, 50.0}) {
    const double u_target = re_target * kBedFluid.mu / (kBedFluid.rho * kD);
    const double g = homogeneous_bed(eps, u_target, kBedFluid, kD, DragModel::beetstra);
    const BedResult r = run_bed(g, DragModel::beetstra);
    const double re = kBedFluid.rho * r.u * kD / kBedFluid.mu;
    std::printf(
        "Beetstra bed, Re_p = %.3g: G = %.5e Pa/m, U = %.5e m/s after %d steps (|dU|/U %.1e), cell alpha_f "
        "in "
        "[%.3f, %.3f]\n",
        re, g, r.u, r.steps, r.last_change, r.alpha_lo, r.alpha_hi);
    EXPECT_LT(r.last_change, 1e-6) << "not steady";
    char what[96];
    std::snprintf(what, sizeof what, "  Re %.3g: homogeneous Beetstra G(U) vs imposed G", re);
    EXPECT_LT(test::report(what, homogeneous_bed(eps, r.u, kBedFluid, kD, DragModel::beetstra), g, 0.10,
                           "acceptance criterion: the unresolved bed within 10%"),
              0.10);
    const double law_vs_ergun =
        homogeneous_bed(eps, r.u, kBedFluid, kD, DragModel::beetstra) / ergun(eps, r.u, kBedFluid, kD) - 1;
    std::snprintf(what, sizeof what, "  Re %.3g: Ergun dP/L(U) vs imposed G (law: %+.1f%%)", re,
                  100 * law_vs_ergun);
    test::report(what, ergun(eps, r.u, kBedFluid, kD), g, 0.0, "information: the law is not Ergun");
  }
}

// ---- 2. Hindered settling --------------------------------------------------------------------------------

const fluid::Phase kViscous{1000.0, 0.5};
constexpr int kSusCells[3] = {4, 4, 6};
constexpr double kSusCell = 3.0 * kD;
constexpr double kG = 9.81;

// Slip w with F = eps (rho_p - rho_f) V g (see the file comment); returns the grain speed eps w.
double hindered_velocity(double eps, double d, const fluid::Phase& f, DragModel m) {
  const double target = eps * (kRhoP - f.rho) * sphere_volume(d) * kG;
  double lo = 0.0, hi = 10.0;
  for (int it = 0; it < 200; ++it) {
    const double w = 0.5 * (lo + hi);
    (drag_coefficient(m, d, f.rho, f.mu, eps, w).beta * w > target ? hi : lo) = w;
  }
  return eps * 0.5 * (lo + hi);
}

struct SettlingResult {
  double eps = 0.0;            // mean alpha_f of the cell layers off the floor and the lid, at the start
  double eps_box = 0.0;        // 1 - N V_p / V_box
  double eps_at_grains = 0.0;  // mean alpha_f at the measured grains (kernel average), at the start
  double v = 0.0;              // mean grain velocity in the middle half, over the window (> 0 downward)
  double v_early = 0.0;        // the same over [10, 20] tau_p (transient check)
  std::size_t grains = 0, measured = 0;
};

SettlingResult run_suspension(double phi, DragModel model) {
  const double lx = kSusCells[0] * kSusCell, ly = kSusCells[1] * kSusCell, lz = kSusCells[2] * kSusCell;
  // phi is the solid fraction of the volume open to centres (no centre within 0.51 d of the floor and lid).
  const double wall_gap = 0.51 * kD;
  const auto n =
      static_cast<std::size_t>(std::lround(phi * lx * ly * (lz - 2 * wall_gap) / sphere_volume(kD)));
  // x: the fluid is periodic and the DEM has no end walls (end_walls = false), so the grains are placed
  // periodically in x (the DEM computes no contacts across x = 0 = L; the grains move ~0.02 d in this test)
  // and kept 0.02 d inside [0, L] so none leaves the tank. y: periodic in both. z: floor and lid, centres at
  // least a radius (plus the gap) inside.
  const std::vector<dem::Vec3> centres =
      test::random_suspension(n, kD, {lx, ly, lz}, {kSusCells[0], kSusCells[1], kSusCells[2]},
                              {0.02 * kD, 0.0, wall_gap}, {true, true, false}, 11);
  const dem::MaterialSet mats = test::glass_set();
  dem::EngineConfig ecfg = test::box_engine(lx, ly, lz, true, 1.0, kG);
  ecfg.tank.end_walls = false;
  ecfg.dt = 0.125 * dem::rayleigh_time(0.5 * kD, mats.grains[0]);
  dem::Engine engine(ecfg, mats, grains_at(centres, kD));

  fluid::Boundaries bc;  // walls at the floor and the lid
  for (int d = 0; d < 2; ++d) bc.at(d, 0).kind = bc.at(d, 1).kind = fluid::BcKind::kPeriodic;
  fluid::FluidSolver fluid(test::box_fluid(lx, ly, lz, kSusCell, bc, kViscous, kViscous, kG));
  fluid.set_alpha1([](double, double, double) { return 1.0; });
  fluid.set_hydrostatic_pressure();

  CouplingConfig cfg;
  cfg.drag_model = model;
  cfg.coupling_interval = 10 * ecfg.dt;  // tau_p / 11
  CfdDemCoupling coupling(engine, fluid, cfg);
  for (const std::string& w : coupling.warnings()) std::printf("  warning: %s\n", w.c_str());

  SettlingResult r;
  r.grains = n;
  r.eps_box = 1 - static_cast<double>(n) * sphere_volume(kD) / (lx * ly * lz);
  {
    // The floor and lid layers hold fewer grains (no centre within a radius of the wall): leave them out.
    const std::vector<double>& a = coupling.void_fraction();
    const std::size_t layer = static_cast<std::size_t>(kSusCells[0] * kSusCells[1]);
    double s = 0.0;
    for (std::size_t c = layer; c < a.size() - layer; ++c) s += a[c];
    r.eps = s / static_cast<double>(a.size() - 2 * layer);
  }
  const double tau = kRhoP * kD * kD / (18.0 * kViscous.mu);
  auto in_middle = [&](double z) { return z > 0.25 * lz && z < 0.75 * lz; };
  {
    const dem::ParticleStore& p = engine.particles();
    double s = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (in_middle(p.z[i])) {
        s += coupling.void_fraction_at_grain(i);
        ++r.measured;
      }
    r.eps_at_grains = s / static_cast<double>(r.measured);
  }
  double sum = 0.0, sum_early = 0.0;
  long samples = 0, samples_early = 0;
  while (coupling.time() < 40 * tau) {
    coupling.step();
    const double t = coupling.time();
    if (t < 10 * tau) continue;
    const dem::ParticleStore& p = engine.particles();
    double s = 0.0;
    std::size_t m = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (in_middle(p.z[i])) {
        s -= p.vz[i];
        ++m;
      }
    if (t < 20 * tau) {
      sum_early += s / static_cast<double>(m);
      ++samples_early;
    } else {
      sum += s / static_cast<double>(m);
      ++samples;
    }
  }
  r.v = sum / static_cast<double>(samples);
  r.v_early = sum_early / static_cast<double>(samples_early);
  return r;
}

TEST(CouplingBeds, HinderedSettlingFollowsRichardsonZaki) {
  const double vt0 = test::terminal_velocity(kD, kRhoP, kViscous.rho, kViscous.mu, kG);
  std::printf(
      "hindered settling: d = %.1f mm, rho_p %.0f, fluid rho %.0f mu %.2f Pa s; single grain v_t0 = "
      "%.4e m/s (Re %.1e), tau_p = %.2e s\n",
      1e3 * kD, kRhoP, kViscous.rho, kViscous.mu, vt0, kViscous.rho * vt0 * kD / kViscous.mu,
      kRhoP * kD * kD / (18 * kViscous.mu));
  double sxx = 0, sxy_sim = 0, sxy_ref = 0;
  for (double phi : {0.05, 0.1, 0.2, 0.3}) {
    const SettlingResult r = run_suspension(phi, DragModel::di_felice);
    const double ref = hindered_velocity(r.eps, kD, kViscous, DragModel::di_felice);
    std::printf(
        "phi %.2f: %zu grains (%zu in the middle half), eps %.4f (box %.4f, mean alpha_f at the grains "
        "%.4f); "
        "v over [10, 20] tau_p %.4e, over [20, 40] tau_p %.4e m/s\n",
        phi, r.grains, r.measured, r.eps, r.eps_box, r.eps_at_grains, r.v_early, r.v);
    char what[96];
    std::snprintf(what, sizeof what, "  phi %.2f: hindered settling velocity [m/s]", phi);
    EXPECT_LT(
        test::report(what, ref, r.v, 0.10, "acceptance criterion: Richardson-Zaki / Di Felice within 10%"),
        0.10);
    const double x = std::log(r.eps);
    sxx += x * x;
    sxy_sim += x * std::log(r.v / vt0);
    sxy_ref += x * std::log(ref / vt0);
  }
  // Least-squares n of v / v_t0 = eps^n (through the origin in log-log).
  EXPECT_LT(test::report("Richardson-Zaki exponent n (fit over the four fractions)", sxy_ref / sxx,
                         sxy_sim / sxx, 0.10, "consistent with the Di Felice voidage function"),
            0.10);
}

// Beetstra et al. (2007) in the same suspensions, against the law's own equilibrium (F = F0 + F1 at the slip
// w of the same derivation; Stokes regime: v_p / v_t0 = alpha_f / F0(phi)) within the 10% acceptance
// criterion. The law is a fit to fixed random arrays; Richardson & Zaki (1954, n = 4.65 for Re < 0.2)
// describe freely settling suspensions, and the law's equilibrium lies well below them: alpha_f / F0 vs
// alpha_f^4.65 is 31% / 40% / 46% / 48% lower at phi = 0.05 / 0.1 / 0.2 / 0.3 (from the formulas; an
// effective exponent of ~7), which the test prints.
TEST(CouplingBeds, BeetstraHinderedSettling) {
  const double vt0 = test::terminal_velocity(kD, kRhoP, kViscous.rho, kViscous.mu, kG, DragModel::beetstra);
  std::printf("Beetstra hindered settling: single grain v_t0 = %.4e m/s (Stokes %.4e)\n", vt0,
              (kRhoP - kViscous.rho) * kG * kD * kD / (18 * kViscous.mu));
  double sxx = 0, sxy_sim = 0, sxy_ref = 0;
  for (double phi : {0.05, 0.1, 0.2, 0.3}) {
    const SettlingResult r = run_suspension(phi, DragModel::beetstra);
    const double ref = hindered_velocity(r.eps, kD, kViscous, DragModel::beetstra);
    std::printf("phi %.2f: %zu grains, eps %.4f; v over [10, 20] tau_p %.4e, over [20, 40] tau_p %.4e m/s\n",
                phi, r.grains, r.eps, r.v_early, r.v);
    char what[96];
    std::snprintf(what, sizeof what, "  phi %.2f: Beetstra hindered settling velocity [m/s]", phi);
    EXPECT_LT(test::report(what, ref, r.v, 0.10, "acceptance criterion: the model's equilibrium within 10%"),
              0.10);
    std::snprintf(what, sizeof what, "  phi %.2f: vs Richardson-Zaki v_t0 eps^4.65", phi);
    test::report(what, vt0 * std::pow(r.eps, 4.65), r.v, 0.0, "information: fixed-array law, not RZ");
    const double x = std::log(r.eps);
    sxx += x * x;
    sxy_sim += x * std::log(r.v / vt0);
    sxy_ref += x * std::log(ref / vt0);
  }
  EXPECT_LT(test::report("Beetstra effective exponent n (fit over the four fractions)", sxy_ref / sxx,
                         sxy_sim / sxx, 0.10, "consistent with the law's own equilibrium"),
            0.10);
}

}  // namespace
}  // namespace grainflow::coupling
