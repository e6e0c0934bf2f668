// Verification: the column fill reaches phi0 = 0.61 +- 0.01 in its interior, stays at rest behind the closed
// gate, carries vertical colour strips, and is deterministic for a seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/packing.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

PackingConfig small_column(double l0, double h0) {
  PackingConfig c;
  c.column_length = l0;
  c.column_height = h0;
  c.width = 0.004;
  c.diameter = 8e-4;
  c.phi_target = 0.61;
  c.grain = glass();
  c.wall = glass();
  c.grain_grain = Interaction{0.9, 0.4, 0.0};
  c.grain_wall = Interaction{0.9, 0.4, 0.0};
  c.strips = 4;
  c.threads = 2;
  return c;
}

}  // namespace

// Column size: the CI (verification) build packs l0 x h0 = 12 x 8 mm (~790 grains); the `slow` build packs
// 16 x 12 mm (~1750 grains, interior further from the walls).
// The suite names differ so that CTest sees distinct tests (and labels) for the two executables.
#ifdef GRAINFLOW_DEM_SLOW
constexpr double kL0 = 0.016, kH0 = 0.012;
#define DEM_PACKING_SUITE DemPackingSlow
#else
constexpr double kL0 = 0.012, kH0 = 0.008;
#define DEM_PACKING_SUITE DemPacking
#endif

TEST(DEM_PACKING_SUITE, ReachesTargetSolidFractionAndStaysAtRest) {
  const PackingConfig cfg = small_column(kL0, kH0);
  const PackingResult r = pack_column(cfg);
  std::printf("packing: %zu grains, %llu fill + %llu restore steps, surface %.4f m (h0 %.4f m), settled %d\n",
              r.particles.size(), static_cast<unsigned long long>(r.fill_steps),
              static_cast<unsigned long long>(r.restore_steps), r.surface_height, cfg.column_height,
              r.settled);
  std::printf("phi(z) profile (column interior, slabs of d):\n");
  for (const auto& s : r.profile) std::printf("  z = %.4f m  phi = %.3f\n", s.z, s.phi);
  EXPECT_TRUE(r.settled);
  // tolerance 0.01 (paper: 0.61 +- 0.005)
  EXPECT_NEAR(r.phi, 0.61, 0.01) << "interior phi0";
  std::printf("interior phi0: target 0.610, achieved %.4f (tol 0.01; paper 0.61 +- 0.005)\n", r.phi);

  // Closed gate, true friction, same engine (contact histories kept): the settled column stays at rest
  // (the packing's rest criterion: max speed < 1e-3 m/s).
  std::printf("closed gate, %llu more steps: max speed %.3e m/s (tol 1e-3: at rest)\n",
              static_cast<unsigned long long>(cfg.rest_check_steps), r.rest_max_speed);
  EXPECT_LT(r.rest_max_speed, 1e-3);

  // Strips: colour from the initial x, so the mean x of each colour increases with the colour.
  double prev = -1.0;
  for (int c = 0; c < cfg.strips; ++c) {
    double sx = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < r.particles.size(); ++i)
      if (r.particles.color[i] == c) {
        sx += r.particles.x[i];
        ++n;
      }
    ASSERT_GT(n, 0);
    EXPECT_GT(sx / n, prev);
    prev = sx / n;
  }
}

#ifndef GRAINFLOW_DEM_SLOW
TEST(DemPacking, DeterministicForASeedAndThreadCount) {
  PackingConfig cfg = small_column(0.006, 0.004);
  cfg.max_fill_steps = 2000;
  cfg.restore_steps = 1000;
  cfg.check_every = 1000;
  const PackingResult a = pack_column(cfg);
  cfg.threads = 1;
  const PackingResult b = pack_column(cfg);
  ASSERT_EQ(a.particles.size(), b.particles.size());
  EXPECT_EQ(a.particles.id, b.particles.id);
  EXPECT_EQ(0, std::memcmp(a.particles.z.data(), b.particles.z.data(), a.particles.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a.particles.x.data(), b.particles.x.data(), a.particles.size() * sizeof(double)));
  cfg.seed = 2;
  const PackingResult c = pack_column(cfg);
  EXPECT_NE(0, std::memcmp(a.particles.z.data(), c.particles.z.data(), a.particles.size() * sizeof(double)));
}

namespace {

// The column's DEM with `rattlers` grains more that never come to rest (at 1 mm/s, twice the restore's speed
// threshold): what a million-grain column looks like to the restore, where some grain always moves.
class WithRattlers final : public PackingDem {
 public:
  WithRattlers(std::unique_ptr<PackingDem> dem, std::uint64_t rattlers)
      : dem_(std::move(dem)), rattlers_(rattlers) {}
  void run(std::uint64_t steps) override { dem_->run(steps); }
  double time() const override { return dem_->time(); }
  double kinetic_energy() override { return dem_->kinetic_energy(); }
  double max_speed() override { return std::max(dem_->max_speed(), 1e-3); }
  std::uint64_t grains_faster_than(double speed) override {
    return dem_->grains_faster_than(speed) + (speed <= 1e-3 ? rattlers_ : 0);
  }
  double total_mass() const override { return dem_->total_mass(); }
  void set_materials(bool filling) override { dem_->set_materials(filling); }
  void stop_grains() override { dem_->stop_grains(); }
  void quench_grains() override { dem_->quench_grains(); }
  ParticleStore grains() override { return dem_->grains(); }
  EngineState state() override { return dem_->state(); }
  void resume(const EngineState& state, bool filling) override { dem_->resume(state, filling); }

 private:
  std::unique_ptr<PackingDem> dem_;
  std::uint64_t rattlers_;
};

}  // namespace

// The restore ends once at most floor(fast_grain_share N) grains are at the speed threshold or above: one
// grain that never stops holds the every-grain test (share 0; the column quenched as a large one) to its
// first settle (quench_after steps), the quench and a whole second settle, and the packing is reported
// unsettled; a share that allows one grain ends the restore at the first check where the other grains are
// below the threshold, and the column is at rest behind the gate and at phi0 like the one-process packing
// above. Both start from the same fill, so the quenched column's phi0 against the other's is what the quench
// does to the packing.
TEST(DemPacking, TheRestoreEndsWithAShareOfTheGrainsStillAboveTheSpeedThreshold) {
  PackingConfig cfg = small_column(kL0, kH0);
  cfg.restore_steps = 10000;
  cfg.quench_min_grains = 0;  // this column quenched as a large one is
  cfg.quench_after = 4000;
  cfg.make_dem = [](const PackingConfig& c, ParticleStore lattice) -> std::unique_ptr<PackingDem> {
    return std::make_unique<WithRattlers>(one_process_packing_dem(c, std::move(lattice)), 1);
  };
  cfg.fast_grain_share = 0.0;
  const PackingResult every = pack_column(cfg);
  const double n = static_cast<double>(every.particles.size());
  cfg.fast_grain_share = 1.5 / n;  // floor(1.5) = 1 grain allowed
  const PackingResult share = pack_column(cfg);
  // The real grains after the rest check (rest_max_speed includes the rattler).
  auto real_max_speed = [](const ParticleStore& q) {
    double v = 0.0;
    for (std::size_t i = 0; i < q.size(); ++i)
      v = std::max(v, std::sqrt(q.vx[i] * q.vx[i] + q.vy[i] * q.vy[i] + q.vz[i] * q.vz[i]));
    return v;
  };
  const double rest_speed = real_max_speed(share.particles),
               quenched_rest_speed = real_max_speed(every.particles);
  std::printf(
      "%zu grains and a rattler: every grain below 5e-4 m/s: settled %d after %llu restore steps (quenched "
      "%d "
      "for %llu steps), phi0 %.4f, rest max speed %.3g m/s; all but one: settled %d after %llu, phi0 %.4f, "
      "rest max speed %.3g m/s\n",
      every.particles.size(), every.settled, static_cast<unsigned long long>(every.restore_steps),
      every.quenched, static_cast<unsigned long long>(every.quench_steps), every.phi, quenched_rest_speed,
      share.settled, static_cast<unsigned long long>(share.restore_steps), share.phi, rest_speed);
  EXPECT_FALSE(every.settled);
  EXPECT_TRUE(every.quenched);
  EXPECT_EQ(every.quench_steps, cfg.quench_steps);
  EXPECT_EQ(every.restore_steps, cfg.quench_after + cfg.restore_steps);
  EXPECT_EQ(every.fast_grains, 1u);  // the rattler
  // The quench relaxes the packing, it does not compact it: phi0 within 0.003 of the same fill restored
  // without one (0.003: the seed-to-seed scale of phi0, packing.cpp's calibration notes), and the real
  // grains at rest behind the gate (1e-3 m/s, the packing's rest criterion).
  EXPECT_NEAR(every.phi, share.phi, 0.003);
  EXPECT_LT(quenched_rest_speed, 1e-3);
  EXPECT_TRUE(share.settled);
  EXPECT_FALSE(share.quenched);
  EXPECT_LE(share.restore_steps, cfg.quench_after);
  EXPECT_EQ(share.fast_grains, 1u);
  EXPECT_NEAR(share.phi, 0.61, 0.01) << "interior phi0";  // as above (paper: 0.61 +- 0.005)
  // The real grains at rest behind the closed gate (the packing's rest criterion, max speed < 1e-3 m/s).
  EXPECT_LT(rest_speed, 1e-3);
  cfg.fast_grain_share = 0.02;
  EXPECT_THROW(pack_column(cfg), std::invalid_argument);
}

namespace {

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

// A packing continued from any of its checkpoints is bitwise the packing it was cut from: checkpoints at a
// check of the fill, at the fill's end, at a check of the first settle, at its end, and then, for a column
// quenched (quench_min_grains 0), at a check of the quench, at its end and at a check of the second settle;
// for one whose grains are all stopped once (the default below 100 000 grains), at a check of the second
// settle. Each through the binary format. The rattler of the test above holds the every-grain restore to
// the second settle, so that every stage is cut.
class DemPackingCheckpoint : public ::testing::TestWithParam<bool> {};

TEST_P(DemPackingCheckpoint, APackingContinuedFromItsCheckpointIsBitwiseTheUncutOne) {
  const bool quench = GetParam();
  PackingConfig cfg = small_column(kL0, kH0);
  cfg.restore_steps = 3000;
  if (quench) cfg.quench_min_grains = 0;
  cfg.fast_grain_share = 0.0;
  cfg.make_dem = [](const PackingConfig& c, ParticleStore lattice) -> std::unique_ptr<PackingDem> {
    return std::make_unique<WithRattlers>(one_process_packing_dem(c, std::move(lattice)), 1);
  };
  using Stage = PackingCheckpoint::Stage;
  using Moment = PackingConfig::CheckpointMoment;
  struct Cut {
    Moment moment;
    Stage stage;
    std::string bytes;
  };
  std::vector<Cut> cuts;
  Moment moment = Moment::check;
  cfg.checkpoint_due = [&](const PackingProgress&, Moment m) {
    moment = m;
    return true;
  };
  cfg.save_checkpoint = [&](const PackingCheckpoint& c) {
    cuts.push_back({moment, c.stage, encode_packing_checkpoint(c)});
  };
  const PackingResult uncut = pack_column(cfg);
  ASSERT_EQ(uncut.quenched, quench);  // both settles ran
  ASSERT_EQ(uncut.velocities_reset, !quench);
  EXPECT_EQ(uncut.checkpoints_written, cuts.size());
  auto pick = [&](Moment m, Stage s, bool last) -> const Cut* {
    const Cut* found = nullptr;
    for (const Cut& c : cuts)
      if (c.moment == m && c.stage == s && (!found || last)) found = &c;
    return found;
  };
  std::vector<const Cut*> chosen = {pick(Moment::check, Stage::fill, false),
                                    pick(Moment::stage_end, Stage::restore, false),
                                    pick(Moment::check, Stage::restore, true)};
  if (quench) {
    for (const Cut* c :
         {pick(Moment::stage_end, Stage::quench, false), pick(Moment::check, Stage::quench, false),
          pick(Moment::stage_end, Stage::restore_after_quench, false),
          pick(Moment::check, Stage::restore_after_quench, false)})
      chosen.push_back(c);
  } else {
    chosen.push_back(pick(Moment::stage_end, Stage::restore_after_stop, false));
    chosen.push_back(pick(Moment::check, Stage::restore_after_stop, false));
  }
  cfg.checkpoint_due = nullptr;
  cfg.save_checkpoint = nullptr;
  for (const Cut* cut : chosen) {
    ASSERT_NE(cut, nullptr);
    auto c = std::make_shared<const PackingCheckpoint>(decode_packing_checkpoint(cut->bytes));
    const std::weak_ptr<const PackingCheckpoint> held = c;
    PackingConfig run = cfg;
    run.resume_from = c;
    run.threads = 1;  // and on another thread count
    // Moved in as the last reference: pack_column() frees the checkpoint once the DEM holds its state, so
    // it is gone at the first check (a million-grain checkpoint is 0.7 GB).
    c.reset();
    bool freed_at_first_check = false, checked = false;
    run.should_stop = [&](const PackingProgress&) {
      if (!checked) freed_at_first_check = held.expired();
      checked = true;
      return false;
    };
    const PackingResult resumed = pack_column(std::move(run));
    EXPECT_TRUE(checked && freed_at_first_check);
    c = std::make_shared<const PackingCheckpoint>(decode_packing_checkpoint(cut->bytes));
    cfg.resume_from = c;  // for the foreign-column check below
    SCOPED_TRACE("continued from step " + std::to_string(c->total_steps) + ", stage " +
                 std::to_string(static_cast<int>(c->stage)));
    EXPECT_EQ(resumed.resumed_at_step, c->total_steps);
    EXPECT_EQ(resumed.fill_steps, uncut.fill_steps);
    EXPECT_EQ(resumed.restore_steps, uncut.restore_steps);
    EXPECT_EQ(resumed.settled, uncut.settled);
    EXPECT_EQ(resumed.quenched, uncut.quenched);
    EXPECT_EQ(resumed.velocities_reset, uncut.velocities_reset);
    EXPECT_EQ(resumed.quench_steps, uncut.quench_steps);
    EXPECT_EQ(resumed.final_kinetic_ratio, uncut.final_kinetic_ratio);
    EXPECT_EQ(resumed.rest_max_speed, uncut.rest_max_speed);
    EXPECT_EQ(resumed.phi, uncut.phi);
    EXPECT_EQ(resumed.particles.id, uncut.particles.id);
    for (auto field : {&ParticleStore::x, &ParticleStore::y, &ParticleStore::z, &ParticleStore::vx,
                       &ParticleStore::vy, &ParticleStore::vz, &ParticleStore::wx})
      EXPECT_TRUE(same_bits(resumed.particles.*field, uncut.particles.*field));
  }
  std::printf("%zu grains (%s): %zu checkpoints (fill %llu, restore %llu steps), %zu continued bitwise\n",
              uncut.particles.size(), quench ? "quenched" : "every grain stopped once", cuts.size(),
              static_cast<unsigned long long>(uncut.fill_steps),
              static_cast<unsigned long long>(uncut.restore_steps), chosen.size());
  // A checkpoint of another column is refused by name.
  PackingConfig other = cfg;
  other.column_length = 0.5 * kL0;
  EXPECT_THROW(pack_column(other), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(DemPacking, DemPackingCheckpoint, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return i.param ? std::string("Quenched") : std::string("StoppedOnce");
                         });

// The checkpoint's binary format rejects a truncated, corrupt or foreign block with a StateFormatError.
TEST(DemPacking, APackingCheckpointThatIsTruncatedOrCorruptIsRefused) {
  PackingConfig cfg = small_column(0.006, 0.004);
  cfg.max_fill_steps = 2000;
  cfg.restore_steps = 1000;
  PackingCheckpoint c;
  cfg.checkpoint_due = [](const PackingProgress& p, PackingConfig::CheckpointMoment) {
    return p.stage == PackingProgress::Stage::fill;
  };
  cfg.save_checkpoint = [&](const PackingCheckpoint& cut) { c = cut; };
  const PackingResult r = pack_column(cfg);
  ASSERT_EQ(r.checkpoints_written, 2u);  // the fill's one check before its last, and the fill's end
  c.fill_steps = 7000;                   // values to find again
  c.fill_settled = true;
  const std::string bytes = encode_packing_checkpoint(c);
  const PackingCheckpoint back = decode_packing_checkpoint(bytes);
  EXPECT_EQ(back.stage, PackingCheckpoint::Stage::restore);
  EXPECT_EQ(back.total_steps, 2000u);
  EXPECT_EQ(back.stage_steps, 0u);
  EXPECT_EQ(back.fill_steps, 7000u);
  EXPECT_TRUE(back.fill_settled);
  EXPECT_EQ(back.grains, r.particles.size());
  EXPECT_EQ(encode_packing_checkpoint(back), bytes);
  EXPECT_THROW(decode_packing_checkpoint(bytes.substr(0, bytes.size() - 9)), StateFormatError);
  std::string flipped = bytes;
  flipped[40] ^= 0x10;
  EXPECT_THROW(decode_packing_checkpoint(flipped), StateFormatError);  // in the header block
  flipped = bytes;
  flipped[bytes.size() - 20] ^= 0x10;
  EXPECT_THROW(decode_packing_checkpoint(flipped), StateFormatError);  // in the engine state's block
  EXPECT_THROW(decode_packing_checkpoint(encode_engine_state(c.state)), StateFormatError);
}

TEST(DemPacking, SaveLoadRoundTrip) {
  ParticleStore p;
  p.add(7, {0.001, 0.002, 0.003}, 4e-4, 2500.0, 0, 3);
  p.add(9, {0.004, 0.001, 0.0005}, 4e-4, 2500.0, 0, 1);
  const std::string path = testing::TempDir() + "/dem_pack_roundtrip.bin";
  save_packing(path, p, 2500.0);
  const ParticleStore q = load_packing(path);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q.id, p.id);
  EXPECT_EQ(q.color, p.color);
  EXPECT_EQ(q.x, p.x);
  EXPECT_EQ(q.mass, p.mass);
}

TEST(DemPacking, SolidFractionOfAKnownLattice) {
  // simple cubic lattice of spacing d: phi = pi/6 exactly in any whole number of cells
  ParticleStore p;
  const double d = 1e-3;
  std::uint32_t id = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 10; ++k)
        p.add(id++, {d * (i + 0.5), d * (j + 0.5), d * (k + 0.5)}, 0.5 * d, 2500.0);
  EXPECT_NEAR(solid_fraction(p, 2 * d, 8 * d, 2 * d, 8 * d, 4 * d), M_PI / 6.0, 1e-12);
  // cut through the middle of the spheres: slab fractions must still integrate exactly
  EXPECT_NEAR(solid_fraction(p, 2.5 * d, 7.5 * d, 2.5 * d, 7.5 * d, 4 * d), M_PI / 6.0, 1e-12);
  // cut in y too (the interior between side walls), on cell faces and through the centres
  EXPECT_NEAR(solid_fraction(p, 2 * d, 8 * d, 1 * d, 3 * d, 2 * d, 8 * d), M_PI / 6.0, 1e-12);
  EXPECT_NEAR(solid_fraction(p, 2.5 * d, 7.5 * d, 1.5 * d, 2.5 * d, 2.5 * d, 7.5 * d), M_PI / 6.0, 1e-12);
}

TEST(DemPacking, PolydisperseColumnHasTheSizeDistributionAndReachesPhi0) {
  PackingConfig cfg = small_column(kL0, kH0);
  cfg.size_spread = 0.2;
  cfg.fill_friction = 0.15;
  const PackingResult r = pack_column(cfg);
  const double d = cfg.diameter;
  double smallest = 1.0, largest = 0.0, sum = 0.0;
  for (double radius : r.particles.radius) {
    smallest = std::min(smallest, 2.0 * radius);
    largest = std::max(largest, 2.0 * radius);
    sum += 2.0 * radius;
  }
  const double n = static_cast<double>(r.particles.size());
  std::printf(
      "polydisperse packing: %zu grains, d in [%.4g, %.4g] mm, mean %.4g mm, phi0 %.4f, velocities reset %d, "
      "rest max speed %.3g m/s\n",
      r.particles.size(), 1e3 * smallest, 1e3 * largest, 1e3 * sum / n, r.phi, r.velocities_reset ? 1 : 0,
      r.rest_max_speed);
  EXPECT_TRUE(r.settled);
  // Diameters uniform in d (1 +- 0.2): all inside, and both ends reached (~800 draws).
  EXPECT_GE(smallest, 0.8 * d * (1.0 - 1e-12));
  EXPECT_LE(largest, 1.2 * d * (1.0 + 1e-12));
  EXPECT_LT(smallest, 0.82 * d);
  EXPECT_GT(largest, 1.18 * d);
  // Mean diameter: standard error 0.2 d / sqrt(3 n) ~ 0.4 % of d at n ~ 800; 2 % is five of them.
  EXPECT_NEAR(sum / n, d, 0.02 * d);
  // The grains' real volume fills l0 W h0 at phi0: the count came from the mean volume (pi/6) d^3 (1 + s^2).
  // Sampling: the relative spread of (1 + s u)^3 is ~ s sqrt(3) = 0.35, so the sum's is 0.35 / sqrt(n) ~ 1.2
  // % at n ~ 800; 5 % is four of them (an error in the mean-volume formula, e.g. forgetting 1 + s^2, is 4 %
  // only in the count, but (1 + s)^3 or (1 - s)^3 would be 70 % / 49 %).
  double volume = 0.0;
  for (double radius : r.particles.radius) volume += 4.0 / 3.0 * M_PI * radius * radius * radius;
  EXPECT_NEAR(volume / (kL0 * cfg.width * kH0), cfg.phi_target, 0.05 * cfg.phi_target);
  // tolerance 0.01, as for equal grains (paper: 0.61 +- 0.005)
  EXPECT_NEAR(r.phi, 0.61, 0.01) << "interior phi0";
  EXPECT_LT(r.rest_max_speed, 1e-3);  // at rest behind the closed gate (max speed < 1e-3 m/s)
}
#endif  // GRAINFLOW_DEM_SLOW
