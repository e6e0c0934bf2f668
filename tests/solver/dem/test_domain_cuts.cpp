// The DEM's balanced sub-domains (domain_cuts.hpp): cuts at the weighted quantiles within the width and snap
// constraints, the granularity bound of the balance, and (slow label) the imbalance through a whole column
// collapse on 4 boxes with the cuts re-placed at intervals, against the goal of max/mean <= 1.15.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/domain_cuts.hpp"
#include "grainflow/solver/dem/packing.hpp"

using namespace grainflow::dem;

namespace {

[[maybe_unused]] std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// n grains with x from `xdist` over [0, 0.1] (y uniform over [0, 0.02]), ids in slot order.
template <class Dist>
[[maybe_unused]] ParticleStore grains(std::size_t n, Dist xdist, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> y(0.0, 0.02);
  ParticleStore p;
  for (std::size_t i = 0; i < n; ++i)
    p.add(static_cast<std::uint32_t>(i), {std::clamp(xdist(rng), 0.0, 0.1), y(rng), 0.001}, 4e-4, 2500.0);
  return p;
}

[[maybe_unused]] TankConfig tank() {
  TankConfig t;
  t.length = 0.1;
  t.width = 0.02;
  return t;
}

}  // namespace

#ifndef GRAINFLOW_DEM_SLOW
TEST(DomainCuts, EqualCutsSplitTheTankEvenly) {
  const DomainCuts c = equal_cuts(tank(), DomainCutOptions{4, 2, 0.0, 0.0});
  ASSERT_EQ(c.px(), 4);
  ASSERT_EQ(c.py(), 2);
  EXPECT_DOUBLE_EQ(c.x[1], 0.025);
  EXPECT_DOUBLE_EQ(c.x[4], 0.1);
  EXPECT_DOUBLE_EQ(c.y[1], 0.01);
  EXPECT_EQ(c.box_of(0.03, 0.015), 1 + 4 * 1);
  EXPECT_EQ(c.box_of(-1.0, 5.0), 0 + 4 * 1);  // outside: the nearest box
}

// Along one direction the balance is exact up to one grain: a box holds at most W / p + w_max (the quantile
// plane lies between two grains), so max/mean <= 1 + p w_max / W.
TEST(DomainCuts, SlabsAlongXBalanceToWithinOneGrainsWork) {
  std::exponential_distribution<double> front(60.0);  // a heap at x = 0 thinning out along x, as a deposit
  const ParticleStore p = grains(5000, front, 7);
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> entries(0, 12);
  std::vector<double> work(p.size());
  for (double& w : work) w = 1.0 + entries(rng);
  double total = 0.0, wmax = 0.0;
  for (double w : work) total += w, wmax = std::max(wmax, w);
  for (int px : {2, 3, 4, 8}) {
    const DomainCuts c = balanced_cuts(p, work, tank(), DomainCutOptions{px, 1, 0.0, 0.0});
    const double imb = imbalance(box_work(c, p, work));
    EXPECT_LE(imb, 1.0 + px * wmax / total) << px;
    // Equal cuts of this heap leave the first box with most of the work.
    const double equal = imbalance(box_work(equal_cuts(tank(), DomainCutOptions{px, 1, 0.0, 0.0}), p, work));
    EXPECT_GT(equal, 1.5) << px;
  }
}

// The cuts of a run on ranks (histogram_cuts): a plane lies within the bin where the running sum reaches
// its quantile, so a box's work is off its share by at most the work of the two bins that hold its planes:
// max/mean <= 1 + 2 p b_max / W. Histograms of two halves of the grains, added, give the same cuts as the
// histogram of all (whole-number work sums exactly), which makes the cuts the same on any rank count.
TEST(DomainCuts, HistogramCutsBalanceToWithinTwoBinsAndAddOverParts) {
  std::exponential_distribution<double> front(60.0);
  const ParticleStore p = grains(5000, front, 7);
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> entries(0, 12);
  std::vector<double> work(p.size());
  for (double& w : work) w = 1.0 + entries(rng);
  WorkHistograms all = work_histograms(tank(), 2e-4), first = all, second = all;
  ASSERT_EQ(all.x.size(), 500U);
  ASSERT_EQ(all.y.size(), 100U);
  for (std::size_t i = 0; i < p.size(); ++i) {
    add_work(all, p.x[i], p.y[i], work[i]);
    add_work(i < p.size() / 2 ? first : second, p.x[i], p.y[i], work[i]);
  }
  const double total = std::accumulate(work.begin(), work.end(), 0.0);
  for (const auto* bins : {&all.x, &all.y})
    EXPECT_EQ(std::accumulate(bins->begin(), bins->end(), 0.0), total);
  WorkHistograms summed = first;
  for (std::size_t b = 0; b < summed.x.size(); ++b) summed.x[b] += second.x[b];
  for (std::size_t b = 0; b < summed.y.size(); ++b) summed.y[b] += second.y[b];
  const double bin_max = *std::max_element(all.x.begin(), all.x.end());
  for (int px : {2, 3, 4, 8}) {
    const DomainCutOptions opt{px, 1, 0.0, 0.0};
    const DomainCuts c = histogram_cuts(all, tank(), opt);
    const double imb = imbalance(box_work(c, p, work));
    EXPECT_LE(imb, 1.0 + 2.0 * px * bin_max / total) << px;
    EXPECT_LT(imb, 1.05) << px;  // the bins are fine enough to balance this heap
    const DomainCuts s = histogram_cuts(summed, tank(), opt);
    EXPECT_EQ(s.x, c.x) << px;
    // Against the exact quantiles (balanced_cuts): the planes within a few bins.
    const DomainCuts e = balanced_cuts(p, work, tank(), opt);
    for (std::size_t k = 0; k < c.x.size(); ++k) EXPECT_NEAR(c.x[k], e.x[k], 3 * all.bin_x) << px;
  }
  const DomainCuts c2 = histogram_cuts(all, tank(), DomainCutOptions{4, 2, 0.004, 0.0025});
  const DomainCuts e2 = balanced_cuts(p, work, tank(), DomainCutOptions{4, 2, 0.004, 0.0025});
  EXPECT_EQ(c2.y, e2.y);  // y is uniform: both on the same fluid-cell planes
  EXPECT_THROW(work_histograms(tank(), 0.0), std::invalid_argument);
}

TEST(DomainCuts, WidthAndSnapConstraintsHold) {
  std::exponential_distribution<double> front(200.0);  // nearly all within 10 mm of x = 0
  const ParticleStore p = grains(4000, front, 11);
  const std::vector<double> work(p.size(), 1.0);
  const DomainCutOptions opt{4, 2, 0.004, 0.0025};  // boxes >= 4 mm, cuts on the 2.5 mm fluid cells
  const DomainCuts c = balanced_cuts(p, work, tank(), opt);
  for (const auto* planes : {&c.x, &c.y})
    for (std::size_t k = 1; k < planes->size(); ++k) {
      EXPECT_GE((*planes)[k] - (*planes)[k - 1], 0.005 - 1e-12) << k;  // 4 mm rounded up to 2 cells
      const double cells = (*planes)[k] / 0.0025;
      EXPECT_NEAR(cells, std::round(cells), 1e-9) << k;
    }
  EXPECT_NE(error_of([&] {
              balanced_cuts(p, work, tank(), DomainCutOptions{30, 1, 0.004, 0.0});
            }).find("30 boxes along x"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              balanced_cuts(p, {1.0}, tank(), DomainCutOptions{2, 1, 0.0, 0.0});
            }).find("work"),
            std::string::npos);
}

TEST(DomainCuts, DeterministicAndIndependentOfSlotOrder) {
  std::normal_distribution<double> mid(0.05, 0.01);
  ParticleStore p = grains(3000, mid, 5);
  const std::vector<double> work(p.size(), 1.0);
  const DomainCuts a = balanced_cuts(p, work, tank(), DomainCutOptions{3, 2, 0.0, 0.0});
  std::vector<std::uint32_t> reversed(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) reversed[i] = static_cast<std::uint32_t>(p.size() - 1 - i);
  p.permute(reversed);
  const DomainCuts b = balanced_cuts(p, work, tank(), DomainCutOptions{3, 2, 0.0, 0.0});
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
}

// A heap whose depth across the width changes along x, as a column's corners and walls do: behind (x < 0.05)
// most grains lie at small y, ahead most at large y. The brick's shared y plane suits neither slab; each
// slab's own planes balance it.
TEST(DomainCuts, CutsPerSlabFollowEachSlabsWorkAcrossTheWidth) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ParticleStore p;
  for (std::uint32_t i = 0; i < 6000; ++i) {
    const double x = 0.1 * u(rng);
    const double skew = u(rng) * u(rng);  // piled towards 0
    const double y = 0.02 * (x < 0.05 ? skew : 1.0 - skew);
    p.add(i, {x, y, 0.001}, 4e-4, 2500.0);
  }
  const std::vector<double> work(p.size(), 1.0);
  const DomainCutOptions opt{2, 2, 0.002, 0.0};
  WorkHistograms h = work_histograms(tank(), 1e-4);
  for (std::size_t i = 0; i < p.size(); ++i) add_work(h, p.x[i], p.y[i], work[i]);
  const DomainCuts brick = histogram_cuts(h, tank(), opt);
  std::vector<std::vector<double>> slabs(2, std::vector<double>(h.y.size(), 0.0));
  for (std::size_t i = 0; i < p.size(); ++i) add_slab_work(slabs, brick, h, p.x[i], p.y[i], work[i]);
  const DomainCuts staggered = per_slab_cuts(brick, slabs, h.bin_y, tank(), opt);
  ASSERT_TRUE(staggered.per_slab());
  EXPECT_EQ(staggered.x, brick.x);
  EXPECT_EQ(staggered.y, brick.y);  // the brick's planes kept for the count
  // The slabs' own planes: below the middle behind, above it ahead.
  EXPECT_LT(staggered.slab_y[0][1], 0.01);
  EXPECT_GT(staggered.slab_y[1][1], 0.01);
  // Within each slab the two boxes hold equal work to within a few bins' grains (~2 % here); the brick
  // leaves the box behind at small y with far more than its share.
  const double brick_imbalance = imbalance(box_work(brick, p, work));
  const double slab_imbalance = imbalance(box_work(staggered, p, work));
  EXPECT_GT(brick_imbalance, 1.3);
  EXPECT_LT(slab_imbalance, 1.03);
  // box_of takes the slab's planes: just below and above slab 1's plane, at x = 0.08.
  const double plane = staggered.slab_y[1][1];
  EXPECT_EQ(staggered.box_of(0.08, plane - 1e-6), 1 + 2 * 0);
  EXPECT_EQ(staggered.box_of(0.08, plane + 1e-6), 1 + 2 * 1);
  // The width constraint holds in every slab.
  for (const auto& planes : staggered.slab_y)
    for (std::size_t k = 1; k < planes.size(); ++k) EXPECT_GE(planes[k] - planes[k - 1], 0.002 - 1e-15);
  // One box along y: nothing to stagger.
  EXPECT_FALSE(
      per_slab_cuts(histogram_cuts(h, tank(), {2, 1, 0.0, 0.0}), slabs, h.bin_y, tank(), {2, 1, 0.0, 0.0})
          .per_slab());
}

#else
// A D1-like collapse (a = h0/l0 = 0.5, ~1800 grains of 0.8 mm, periodic slab) to T = t/sqrt(h0/g) = 8 on
// 4 x 1 and 2 x 2 boxes: the cuts are re-placed every `recut` steps from the grains' work then, and the
// imbalance is measured just before each re-cut (the worst moment: the boxes have kept their planes while
// the grains moved). Goal from the distributed-run design: max/mean <= 1.15 throughout.
TEST(DomainCutsSlow, ImbalanceThroughAColumnCollapseOnFourBoxes) {
  PackingConfig pc;
  pc.column_length = 0.02;
  pc.column_height = 0.01;
  pc.width = 0.004;
  pc.diameter = 8e-4;
  pc.size_spread = 0.1;
  pc.grain = grainflow::dem::test::glass();
  pc.wall = grainflow::dem::test::glass();
  pc.grain_grain = Interaction{0.9, 0.4, 0.0};
  pc.grain_wall = Interaction{0.9, 0.4, 0.0};
  pc.threads = 2;
  const PackingResult packed = pack_column(pc);
  ASSERT_TRUE(packed.settled);
  EngineConfig e = packing_engine_config(pc);
  e.tank.length = 0.08;
  e.gate = GateConfig{GateMode::lifting, pc.column_length, pc.gate_thickness, 1.0, 0.0};
  const MaterialSet mats = packing_materials(pc, false);
  const double t_end = 8.0 * std::sqrt(pc.column_height / 9.81);
  const auto steps = static_cast<std::uint64_t>(t_end / e.dt);
  const std::uint64_t recut = 2000;  // about 4 list rebuilds of the spreading front
  const double min_width = 2 * 0.5 * 1.1 * pc.diameter + e.skin;
  std::printf("%zu grains, %llu steps\n", packed.particles.size(), static_cast<unsigned long long>(steps));
  for (const DomainCutOptions opt :
       {DomainCutOptions{4, 1, min_width, 0.0}, DomainCutOptions{2, 2, min_width, 0.0}}) {
    Engine run(e, mats, packed.particles);
    double worst = 1.0, worst_t = 0.0, equal_worst = 1.0;
    DomainCuts cuts =
        balanced_cuts(run.particles(), grain_work(run.neighbors(), run.particles().size()), e.tank, opt);
    for (std::uint64_t done = 0; done < steps; done += recut) {
      run.run(recut);
      const std::vector<double> work = grain_work(run.neighbors(), run.particles().size());
      const double imb = imbalance(box_work(cuts, run.particles(), work));
      if (imb > worst) worst = imb, worst_t = run.time();
      equal_worst =
          std::max(equal_worst, imbalance(box_work(equal_cuts(e.tank, opt), run.particles(), work)));
      cuts = balanced_cuts(run.particles(), work, e.tank, opt);
    }
    std::printf("%d x %d boxes: worst imbalance %.3f at T = %.2f (equal cuts: %.2f)\n", opt.px, opt.py, worst,
                worst_t / std::sqrt(pc.column_height / 9.81), equal_worst);
    EXPECT_LE(worst, 1.15) << opt.px << " x " << opt.py;
  }
}
#endif
