// The measures of the grains split into parts (collapse/grain_series.hpp, collapse/grain_reduction.hpp):
// each part measured by a thread of its own, the parts combined through a reduction between the threads as
// MPI ranks combine theirs. Every measure must be bitwise that of all grains measured at once, whatever the
// split: the exact sums make it so (collapse/exact_sum.hpp).
#include <barrier>
#include <cstring>
#include <functional>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "grainflow/solver/collapse/grain_series.hpp"
#include "random_grains.hpp"

namespace grainflow::collapse {
namespace {

// The reduction among `parts` threads: each writes its values into its slot, all wait, each combines every
// slot in part order into its own values, all wait again before a slot is reused.
class ThreadParts {
 public:
  explicit ThreadParts(int parts) : parts_(parts), barrier_(parts), maxima_(parts), sums_(parts) {}

  class Reduction final : public GrainReduction {
   public:
    Reduction(ThreadParts& shared, int part) : shared_(shared), part_(part) {}
    void max(std::span<double> values) const override {
      shared_.maxima_[part_].assign(values.begin(), values.end());
      shared_.barrier_.arrive_and_wait();
      for (int p = 0; p < shared_.parts_; ++p)
        for (std::size_t i = 0; i < values.size(); ++i)
          values[i] = std::max(values[i], shared_.maxima_[p][i]);
      shared_.barrier_.arrive_and_wait();
    }
    void sum(std::span<ExactSum> values) const override {
      shared_.sums_[part_].assign(values.begin(), values.end());
      shared_.barrier_.arrive_and_wait();
      for (std::size_t i = 0; i < values.size(); ++i) {
        ExactSum all;
        for (int p = 0; p < shared_.parts_; ++p) combine(all, shared_.sums_[p][i]);
        values[i] = all;
      }
      shared_.barrier_.arrive_and_wait();
    }

   private:
    ThreadParts& shared_;
    int part_;
  };

 private:
  int parts_;
  std::barrier<> barrier_;
  std::vector<std::vector<double>> maxima_;
  std::vector<std::vector<ExactSum>> sums_;
};

// Each part's measures, taken by a thread per part.
std::vector<GrainSeries> measure_in_parts(const std::vector<test::RandomGrains>& parts,
                                          const ProfileSettings& s) {
  ThreadParts shared(static_cast<int>(parts.size()));
  std::vector<GrainSeries> out(parts.size());
  std::vector<std::thread> threads;
  for (std::size_t p = 0; p < parts.size(); ++p)
    threads.emplace_back([&, p] {
      const ThreadParts::Reduction reduction(shared, static_cast<int>(p));
      out[p] = measure_grains(parts[p].state(), s, reduction);
    });
  for (auto& t : threads) t.join();
  return out;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expect_same(const GrainSeries& a, const GrainSeries& b, const char* what) {
  EXPECT_TRUE(same_bits(a.profile.x, b.profile.x)) << what;
  EXPECT_TRUE(same_bits(a.profile.h, b.profile.h)) << what;
  const double av[] = {a.collapse.front_x,
                       a.collapse.furthest_grain_x,
                       a.collapse.max_height,
                       a.collapse.solid_volume,
                       a.collapse.volume_under_surface,
                       a.collapse.phi_mean,
                       a.collapse.kinetic_energy,
                       a.collapse.potential_energy,
                       a.collapse.momentum[0],
                       a.collapse.momentum[1],
                       a.collapse.momentum[2],
                       a.collapse.max_speed,
                       a.collapse.moving_fraction,
                       a.deposit.connected_x,
                       a.deposit.x99,
                       a.deposit.x999,
                       a.bulk_speed};
  const double bv[] = {b.collapse.front_x,
                       b.collapse.furthest_grain_x,
                       b.collapse.max_height,
                       b.collapse.solid_volume,
                       b.collapse.volume_under_surface,
                       b.collapse.phi_mean,
                       b.collapse.kinetic_energy,
                       b.collapse.potential_energy,
                       b.collapse.momentum[0],
                       b.collapse.momentum[1],
                       b.collapse.momentum[2],
                       b.collapse.max_speed,
                       b.collapse.moving_fraction,
                       b.deposit.connected_x,
                       b.deposit.x99,
                       b.deposit.x999,
                       b.bulk_speed};
  for (std::size_t i = 0; i < std::size(av); ++i)
    EXPECT_TRUE(same_bits(av[i], bv[i])) << what << ", measure " << i;
  EXPECT_TRUE(same_bits(a.deposit.thickness, b.deposit.thickness)) << what;
}

TEST(GrainSeries, TheMeasuresOfGrainsSplitIntoPartsAreBitwiseThoseOfAllOfThem) {
  constexpr double d = 0.0008, width = 0.004;
  const test::RandomGrains all = test::random_grains(6000, d, width, 11);
  const ProfileSettings s = test::random_grains_settings(d, width);
  const GrainSeries whole = measure_grains(all.state(), s);
  ASSERT_GT(whole.collapse.front_x, 0.04);  // the wedge reaches ~3 l0 = 0.06 m
  ASSERT_GT(whole.collapse.kinetic_energy, 0.0);
  ASSERT_GT(whole.deposit.x99, 0.03);

  // Split by index (every part spread over the tank), along x (parts side by side, as the ranks' boxes),
  // and with an empty part.
  std::vector<test::RandomGrains> by_index, along_x, with_empty;
  for (int p = 0; p < 3; ++p)
    by_index.push_back(all.part([p](std::size_t i) { return i % 3 == static_cast<std::size_t>(p); }));
  for (int p = 0; p < 4; ++p)
    along_x.push_back(all.part([&, p](std::size_t i) {
      return static_cast<int>(all.x[i] / 0.015) == p || (p == 3 && all.x[i] >= 0.06);
    }));
  with_empty.push_back(all.part([](std::size_t i) { return i % 2 == 0; }));
  with_empty.push_back(all.part([](std::size_t) { return false; }));
  with_empty.push_back(all.part([](std::size_t i) { return i % 2 == 1; }));
  std::size_t along_x_grains = 0;
  for (const auto& p : along_x) along_x_grains += p.size();
  ASSERT_EQ(along_x_grains, all.size());

  for (const auto& [name, parts] : {std::pair{"by index", &by_index}, std::pair{"along x", &along_x},
                                    std::pair{"with an empty part", &with_empty}}) {
    const std::vector<GrainSeries> measured = measure_in_parts(*parts, s);
    for (const GrainSeries& m : measured) expect_same(m, whole, name);
  }
}

TEST(GrainSeries, NoGrainsInAnyPartMeasureZero) {
  const ProfileSettings s = test::random_grains_settings(0.0008, 0.004);
  const std::vector<GrainSeries> m = measure_in_parts({test::RandomGrains{}, test::RandomGrains{}}, s);
  for (const GrainSeries& g : m) {
    EXPECT_EQ(g.collapse.front_x, 0.0);
    EXPECT_EQ(g.collapse.kinetic_energy, 0.0);
    EXPECT_EQ(g.deposit.x99, 0.0);
    EXPECT_EQ(g.bulk_speed, 0.0);
  }
}

}  // namespace
}  // namespace grainflow::collapse
