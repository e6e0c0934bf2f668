// Grain-to-grid volume mapping: exact slab fractions, volume conservation, continuity, periodic y.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "grainflow/solver/mapping/solid_fraction_field.hpp"
#include "grainflow/solver/mapping/sphere_volume_split.hpp"

namespace grainflow::mapping {
namespace {

constexpr double pi = std::numbers::pi;

TEST(SphereVolumeSplit, CapFractionMatchesQuadrature) {
  // Reference: integral of the disc area pi (r^2 - z^2) from -r to s r, by composite Simpson with 20000
  // intervals (error ~1e-16 for this cubic integrand), over the sphere volume.
  const double r = 0.7;
  for (double s : {-1.0, -0.75, -0.3, 0.0, 0.2, 0.5, 0.99, 1.0}) {
    const int n = 20000;
    const double a = -r, b = s * r, h = (b - a) / n;
    double sum = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double z = a + i * h;
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      sum += w * pi * (r * r - z * z);
    }
    const double reference = sum * h / 3.0 / (4.0 / 3.0 * pi * r * r * r);
    EXPECT_NEAR(sphere_fraction_below(s), reference, 1e-12) << s;
  }
  EXPECT_EQ(sphere_fraction_below(-3.0), 0.0);
  EXPECT_EQ(sphere_fraction_below(3.0), 1.0);
  EXPECT_NEAR(sphere_fraction_below(0.3) + sphere_fraction_below(-0.3), 1.0, 1e-15);
}

TEST(SphereVolumeSplit, AxisSplitTelescopesToOne) {
  long first = 0;
  double f[8];
  const int n = sphere_axis_split(0.123, 0.04, 0.0, 0.05, first, f, 8);
  EXPECT_EQ(first, 1);
  EXPECT_EQ(n, 3);  // [0.083, 0.163] spans cells 1, 2, 3
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += f[i];
  EXPECT_NEAR(sum, 1.0, 1e-15);
}

UniformGrid box_grid(long nx, long ny, long nz, double h, bool periodic_y) {
  UniformGrid g;
  g.spacing[0] = g.spacing[1] = g.spacing[2] = h;
  g.cells[0] = nx;
  g.cells[1] = ny;
  g.cells[2] = nz;
  g.periodic_y = periodic_y;
  return g;
}

TEST(SolidFractionField, ConservesSolidVolumeTo1e12) {
  // Acceptance criterion: the mapping conserves the total solid volume to 1e-12 (relative) before clipping.
  const auto grid = box_grid(20, 3, 20, 0.0025, true);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0.001, 0.049), uy(-0.002, 0.0095), uz(0.001, 0.049),
      ur(0.0003, 0.0005);
  std::vector<double> x, y, z, r;
  double total = 0.0;
  for (int p = 0; p < 5000; ++p) {
    x.push_back(ux(rng));
    y.push_back(uy(rng));  // some across the periodic seam
    z.push_back(uz(rng));
    r.push_back(ur(rng));
    total += 4.0 / 3.0 * pi * std::pow(r.back(), 3);
  }
  const auto result = solid_fraction_field({x, y, z, r}, grid);
  double field_sum = 0.0;
  for (double f : result.solid_fraction) field_sum += f * grid.cell_volume();
  EXPECT_NEAR(result.mapped_volume / total, 1.0, 1e-12);
  EXPECT_NEAR(field_sum / total, 1.0, 1e-12);
  EXPECT_EQ(result.outside_volume, 0.0);
}

TEST(SolidFractionField, OneGrainInsideOneCell) {
  const auto grid = box_grid(4, 4, 4, 0.01, false);
  const std::vector<double> x{0.015}, y{0.015}, z{0.015}, r{0.002};
  const auto result = solid_fraction_field({x, y, z, r}, grid);
  const double expected = 4.0 / 3.0 * pi * 8e-9 / 1e-6;
  EXPECT_NEAR(result.solid_fraction[grid.index(1, 1, 1)], expected, 1e-15);
}

TEST(SolidFractionField, ChangesContinuouslyAsAGrainCrossesAFace) {
  // Moving the grain by delta changes any cell by at most ~ (1.5 delta / r) of the grain's share
  // (|dF/ds| <= 3/4), so no cell jumps when the centre crosses a face.
  const auto grid = box_grid(4, 1, 1, 0.01, true);
  const double r = 0.002, delta = 1e-5;
  const double share = 4.0 / 3.0 * pi * r * r * r / grid.cell_volume();
  std::vector<double> previous;
  for (double cx = 0.005; cx < 0.025; cx += delta) {
    const std::vector<double> x{cx}, y{0.005}, z{0.005}, rr{r};
    const auto field = solid_fraction_field({x, y, z, rr}, grid).solid_fraction;
    if (!previous.empty()) {
      for (std::size_t c = 0; c < field.size(); ++c) {
        ASSERT_LE(std::abs(field[c] - previous[c]), 0.75 * delta / r * share * 1.0001) << cx;
      }
    }
    previous = field;
  }
}

TEST(SolidFractionField, PeriodicSlabWrapsAndWallsReportOutsideVolume) {
  const auto grid = box_grid(2, 2, 2, 0.01, true);
  const std::vector<double> x{0.01}, y{0.0}, z{0.01}, r{0.003};  // centred on the periodic seam
  const auto wrapped = solid_fraction_field({x, y, z, r}, grid);
  EXPECT_EQ(wrapped.outside_volume, 0.0);
  EXPECT_NEAR(wrapped.solid_fraction[grid.index(0, 0, 0)], wrapped.solid_fraction[grid.index(0, 1, 0)],
              1e-15);

  const std::vector<double> xw{-0.001}, yw{0.01}, zw{0.01}, rw{0.003};  // poking through the x = 0 wall
  const auto walled = solid_fraction_field({xw, yw, zw, rw}, grid);
  const double total = 4.0 / 3.0 * pi * 27e-9;
  EXPECT_GT(walled.outside_volume, 0.0);
  EXPECT_NEAR((walled.outside_volume + walled.mapped_volume) / total, 1.0, 1e-12);
}

}  // namespace
}  // namespace grainflow::mapping
