// Unit tests of the coupling's parts: the drag laws (Di Felice, Beetstra, the registry) and the grain-to-cell
// kernel.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include "grainflow/solver/coupling/di_felice_drag.hpp"
#include "grainflow/solver/coupling/drag_models.hpp"
#include "grainflow/solver/coupling/grain_cell_map.hpp"

namespace grainflow::coupling {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Stokes limit: C_d -> 23.04/Re, chi -> 3.7, F = 2.88 pi mu d alpha^(1 - chi) du (di_felice_drag.hpp).
TEST(CouplingDrag, StokesLimit) {
  const double d = 2e-4, rho = 1000.0, mu = 1e-3;
  for (double alpha : {1.0, 0.6, 0.4}) {
    const DragCoefficient c = di_felice_drag(d, rho, mu, alpha, 1e-14);
    const double expected = 2.88 * kPi * mu * d * std::pow(alpha, 1.0 - 3.7);
    // At Re = 2e-12 the 0.63 term adds 2 (0.63/4.8) sqrt(Re) = 4e-7 relative; chi = 3.7 to 1e-20.
    EXPECT_NEAR(c.beta / expected, 1.0, 1e-5) << "alpha " << alpha;
    EXPECT_NEAR(c.chi, 3.7, 1e-6);
  }
  // Zero slip is finite and continuous.
  const DragCoefficient zero = di_felice_drag(d, rho, mu, 1.0, 0.0);
  EXPECT_NEAR(zero.beta / (2.88 * kPi * mu * d), 1.0, 1e-12);
}

// At high Re C_d -> 0.63^2 = 0.3969 (Dallavalle); chi at Re = 10^1.5 is 3.7 - 0.65 = 3.05 (Di Felice's
// minimum).
TEST(CouplingDrag, NewtonRegimeAndVoidageExponent) {
  const double d = 1e-3, rho = 1000.0, mu = 1e-3;
  const double u_hi = 1e7 * mu / (rho * d);  // Re = 1e7
  const DragCoefficient hi = di_felice_drag(d, rho, mu, 1.0, u_hi);
  const double cd = hi.beta / (0.125 * rho * kPi * d * d * u_hi);
  EXPECT_NEAR(cd, std::pow(0.63 + 4.8 / std::sqrt(1e7), 2), 1e-12);
  const double u_mid = std::pow(10.0, 1.5) * mu / (rho * d);
  EXPECT_NEAR(di_felice_drag(d, rho, mu, 1.0, u_mid).chi, 3.05, 1e-12);
  // Force F = beta |du| grows monotonically with the slip.
  double last = 0.0;
  for (double u = 1e-6; u < 10.0; u *= 1.7) {
    const double f = di_felice_drag(d, rho, mu, 0.5, u).beta * u;
    EXPECT_GT(f, last);
    last = f;
  }
}

// Every registered law parses from its name and back; Di Felice through the registry is bit for bit the
// function the coupling always called (the golden runs depend on it).
TEST(CouplingDragModels, RegistryRoundTripAndDiFeliceUnchanged) {
  for (const DragModel m : {DragModel::di_felice, DragModel::beetstra}) {
    const auto parsed = parse_drag_model(drag_model_name(m));
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(*parsed, m);
    EXPECT_FALSE(drag_model_description(m).empty());
  }
  EXPECT_FALSE(parse_drag_model("ergun").has_value());
  EXPECT_THROW(drag_model_from_name("wen_yu"), std::invalid_argument);
  for (double alpha : {1.0, 0.7, 0.4})
    for (double slip : {0.0, 1e-4, 0.02, 1.5}) {
      const DragCoefficient a = di_felice_drag(1e-3, 1000.0, 1e-3, alpha, slip);
      const DragCoefficient b = drag_coefficient(DragModel::di_felice, 1e-3, 1000.0, 1e-3, alpha, slip);
      EXPECT_EQ(a.beta, b.beta);
      EXPECT_EQ(a.chi, b.chi);
      EXPECT_EQ(a.reynolds, b.reynolds);
    }
}

// Beetstra et al. (2007) as printed (the form of OpenFOAM's dragModels::Beetstra): F0 + F1 with the
// Re_s^-0.343 and Re_s^(-(1 + 4 phi)/2) terms as written, against the overflow-free form in
// beetstra_drag.hpp; 1e-13 relative is rounding.
double beetstra_as_printed(double phi, double re) {
  const double a = 1.0 - phi;
  const double f0 = 10.0 * phi / (a * a) + a * a * (1.0 + 1.5 * std::sqrt(phi));
  const double f1 = 0.413 * re / (24.0 * a * a) * (1.0 / a + 3.0 * phi * a + 8.4 * std::pow(re, -0.343)) /
                    (1.0 + std::pow(10.0, 3.0 * phi) * std::pow(re, -(1.0 + 4.0 * phi) / 2.0));
  return f0 + f1;
}

TEST(CouplingDragModels, BeetstraMatchesThePrintedCorrelation) {
  const double d = 1e-3, rho = 1000.0, mu = 1e-3;
  for (double phi : {0.0, 0.1, 0.3, 0.45, 0.6})
    for (double re : {1e-3, 0.1, 1.0, 10.0, 100.0, 1000.0}) {
      const double a = 1.0 - phi, slip = re * mu / (a * rho * d);
      const DragCoefficient c = beetstra_drag(d, rho, mu, a, slip);
      EXPECT_NEAR(c.reynolds / re, 1.0, 1e-13);
      const double expected = 3.0 * kPi * mu * d * a * beetstra_as_printed(phi, re);
      EXPECT_NEAR(c.beta / expected, 1.0, 1e-13) << "phi " << phi << " Re " << re;
    }
}

// Limits: zero slip is finite (F1 -> 0) and gives F0; a single grain at zero slip feels exactly Stokes'
// 3 pi mu d (F0(0) = 1, van der Hoef et al. 2005); dense beds at low Re give Carman-Kozeny's 10 phi/alpha^2
// plus the dilute correction alpha^2 (1 + 1.5 sqrt(phi)), 0.7% of it at phi = 0.625.
TEST(CouplingDragModels, BeetstraStokesAndCarmanKozenyLimits) {
  const double d = 2e-4, rho = 1000.0, mu = 1e-3;
  EXPECT_NEAR(beetstra_drag(d, rho, mu, 1.0, 0.0).beta / (3.0 * kPi * mu * d), 1.0, 1e-15);
  for (double phi : {0.1, 0.375, 0.625}) {
    const double a = 1.0 - phi;
    const DragCoefficient c = beetstra_drag(d, rho, mu, a, 0.0);
    ASSERT_TRUE(std::isfinite(c.beta));
    const double f = c.beta / (3.0 * kPi * mu * d * a);
    EXPECT_NEAR(f, 10.0 * phi / (a * a) + a * a * (1.0 + 1.5 * std::sqrt(phi)), 1e-12 * f);
  }
  const double phi = 0.625, a = 1.0 - phi;
  const double f = beetstra_drag(d, rho, mu, a, 0.0).beta / (3.0 * kPi * mu * d * a);
  EXPECT_NEAR(f / (10.0 * phi / (a * a)), 1.0, 0.008);  // + a^2 (1 + 1.5 sqrt(phi)) / (10 phi / a^2) = 0.69%
  // Force F = beta |du| grows monotonically with the slip, for every solid fraction.
  for (double alpha : {1.0, 0.7, 0.4}) {
    double last = 0.0;
    for (double u = 1e-6; u < 10.0; u *= 1.7) {
      const double force = beetstra_drag(1e-3, rho, mu, alpha, u).beta * u;
      EXPECT_GT(force, last);
      last = force;
    }
  }
}

fluid::Grid grid_box(std::array<int, 3> n, fluid::Vec3 len) {
  return fluid::Grid::box(n, len);
}

dem::ParticleStore random_grains(int n, double lx, double ly, double lz, double r, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, lx), uy(0.0, ly), uz(0.0, lz), ur(0.5 * r, r);
  dem::ParticleStore p;
  for (int i = 0; i < n; ++i)
    p.add(static_cast<std::uint32_t>(i), {ux(rng), uy(rng), uz(rng)}, ur(rng), 2500.0);
  return p;
}

// Each grain's weights sum to 1 and the mapped solid volume equals the grains' volume to 1e-12,
// with walls (folded) and periodic directions (wrapped), and for a single periodic cell (the slab).
TEST(CouplingMap, ConservesSolidVolume) {
  for (bool slab : {false, true}) {
    const fluid::Grid g = grid_box({12, slab ? 1 : 5, 9}, {0.012, 0.004, 0.009});
    fluid::Boundaries bc = fluid::Boundaries::open_tank();
    if (!slab) bc.at(1, 0).kind = bc.at(1, 1).kind = fluid::BcKind::kWall;
    // Grains anywhere, including poking through every wall.
    const dem::ParticleStore p = random_grains(500, 0.012, 0.004, 0.009, 4e-4, slab ? 3u : 4u);
    const GrainCellMap map = map_grains_to_cells(g, bc, p);
    ASSERT_EQ(map.grains(), p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      double w = 0.0;
      for (auto e = map.offset[i]; e < map.offset[i + 1]; ++e) {
        EXPECT_LT(map.cell[e], static_cast<std::uint32_t>(g.cells()));
        EXPECT_GE(map.weight[e], 0.0);
        w += map.weight[e];
      }
      EXPECT_NEAR(w, 1.0, 1e-14);
    }
    std::vector<double> alpha;
    const VoidFractionStats s = void_fraction_field(map, p, g, 1e-6, alpha);
    EXPECT_NEAR(s.mapped_volume / s.grain_volume, 1.0, 1e-12) << (slab ? "slab" : "walls");
    double solid = 0.0;
    for (double a : alpha) solid += (1.0 - a) * g.cell_volume();
    EXPECT_NEAR(solid / s.grain_volume, 1.0, 1e-12);
  }
}

// A grain moving across a face changes alpha_f continuously: no jump between nearby positions.
TEST(CouplingMap, VoidFractionContinuousAcrossFaces) {
  const fluid::Grid g = grid_box({4, 4, 4}, {0.004, 0.004, 0.004});
  const fluid::Boundaries bc = fluid::Boundaries::closed_box();
  const double r = 2e-4, vc = g.cell_volume(), vp = 4.0 / 3.0 * kPi * r * r * r;
  double last = -1.0, max_jump = 0.0;
  const double step = 1e-6;  // 1 um steps through the face at x = 1 mm
  for (double x = 0.0007; x <= 0.0013; x += step) {
    dem::ParticleStore p;
    p.add(0, {x, 0.0015, 0.0015}, r, 2500.0);
    std::vector<double> alpha;
    void_fraction_field(map_grains_to_cells(g, bc, p), p, g, 1e-6, alpha);
    const double a0 = alpha[static_cast<std::size_t>(0 + 4 * (1 + 4 * 1))];  // cell (0, 1, 1)
    if (last >= 0.0) max_jump = std::max(max_jump, std::fabs(a0 - last));
    last = a0;
  }
  // The cap fraction F(s) has slope <= 3/4 per radius: |d alpha| <= (3/4)(step/r) V_p/V_c.
  EXPECT_LE(max_jump, 0.75 * step / r * vp / vc * (1 + 1e-9));
  EXPECT_GT(max_jump, 0.0);
}

// Clipping: an overfilled cell is clipped to alpha_min and the removed volume is reported.
TEST(CouplingMap, ClippingIsReported) {
  const fluid::Grid g = grid_box({1, 1, 1}, {0.001, 0.001, 0.001});
  dem::ParticleStore p;
  for (int i = 0; i < 2; ++i) p.add(static_cast<std::uint32_t>(i), {0.0005, 0.0005, 0.0005}, 4.5e-4, 2500.0);
  std::vector<double> alpha;
  const VoidFractionStats s =
      void_fraction_field(map_grains_to_cells(g, fluid::Boundaries::closed_box(), p), p, g, 0.3, alpha);
  const double raw = 1.0 - s.grain_volume / g.cell_volume();
  ASSERT_LT(raw, 0.3);
  EXPECT_DOUBLE_EQ(alpha[0], 0.3);
  EXPECT_EQ(s.clipped_cells, 1u);
  EXPECT_NEAR(s.clipped_volume, (0.3 - raw) * g.cell_volume(), 1e-18);
  EXPECT_NEAR(s.min_raw, raw, 1e-12);
}

}  // namespace
}  // namespace grainflow::coupling
