// The DEM on ranks (distributed_dem.hpp) against one process: a column of grains collapsing as the gate
// lifts, its grains and touching contacts crossing the moving cuts, run on every rank count the test is
// launched with (1-4) and by a one-process engine on each rank; the grain transfer format; the restart from
// a gathered state; determinism; the lost-grain and bad-rank-grid errors.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <string>

#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/parallel/distributed_dem.hpp"
#include "grainflow/solver/parallel/grain_transfer.hpp"
#include "parallel_test_util.hpp"

using namespace grainflow;
using grainflow::parallel::DistributedDem;
using grainflow::parallel::DistributedDemOptions;
using grainflow::parallel::DistributedDemStats;
using grainflow::parallel::testing::in_id_order;

namespace {

constexpr double kDiameter = 1e-3;  // mean grain diameter (m); radii 0.45-0.55 mm
constexpr double kColumnLength = 0.010, kColumnHeight = 0.015;

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

// Glass softened to Y = 5 MPa (a Rayleigh time of 63 us for 1 mm grains, so that 4000 steps reach
// T = t / sqrt(h0 / g) of about 1.5); mu = 0.4, e = 0.9, rolling friction mu_r.
dem::MaterialSet materials(double mu_r) {
  const dem::Material glass{"glass", 2500.0, 5e6, 0.45};
  return dem::MaterialSet::single(glass, dem::Interaction{0.9, 0.4, mu_r}, glass,
                                  dem::Interaction{0.9, 0.4, mu_r});
}

constexpr double kLiftStart = 0.05;  // s: the column settles against the gate first

// A column of l0 x h0 on a jittered lattice (spacing 1.15 d, no initial overlap) against a gate at x = l0
// lifted at 1 m/s from t = 50 ms, in a 50 mm tank `width` wide (periodic slab or side walls).
dem::EngineConfig collapse_config(double width, bool periodic) {
  dem::EngineConfig c;
  c.dt_rayleigh_fraction = 0.15;
  c.skin = 2e-4;
  c.threads = 1;
  c.tank.length = 0.05;
  c.tank.width = width;
  c.tank.height = 0.04;
  c.tank.periodic_y = periodic;
  c.gate = dem::GateConfig{dem::GateMode::lifting, kColumnLength + 1e-4, 0.002, 1.0, kLiftStart};
  return c;
}

dem::ParticleStore column(double width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.02 * kDiameter, 0.02 * kDiameter);
  std::uniform_real_distribution<double> radius(0.45 * kDiameter, 0.55 * kDiameter);
  const double s = 1.15 * kDiameter;
  const int nx = static_cast<int>(kColumnLength / s), ny = static_cast<int>(width / s),
            nz = static_cast<int>(kColumnHeight / s);
  dem::ParticleStore p;
  std::uint32_t id = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        p.add(id++, {(i + 0.5) * s + jitter(rng), (j + 0.5) * s + jitter(rng), (k + 0.5) * s + jitter(rng)},
              radius(rng), 2500.0);
  return p;
}

// The column settled against the gate until it starts to lift (about 5900 steps): the state, with its
// contact and wall histories, the comparisons start from.
dem::EngineState settled_column(const dem::EngineConfig& cfg, const dem::MaterialSet& mats, double width,
                                std::uint64_t seed) {
  dem::Engine e(cfg, mats, column(width, seed));
  e.run(static_cast<std::uint64_t>(kLiftStart / e.config().dt));
  return e.capture_state();
}

struct Difference {
  double position = 0.0;  // max |x - x_ref| / d
  double velocity = 0.0;  // max |v - v_ref| / max |v_ref|
  double force = 0.0;     // max |F - F_ref| / max |F_ref|
};

// Both in id order, the same grains.
Difference difference(const dem::ParticleStore& a, const dem::ParticleStore& ref) {
  Difference d;
  double vmax = 0.0, fmax = 0.0, dv = 0.0, df = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    d.position =
        std::max({d.position, std::fabs(a.x[i] - ref.x[i]) / kDiameter,
                  std::fabs(a.y[i] - ref.y[i]) / kDiameter, std::fabs(a.z[i] - ref.z[i]) / kDiameter});
    vmax = std::max({vmax, std::fabs(ref.vx[i]), std::fabs(ref.vy[i]), std::fabs(ref.vz[i])});
    fmax = std::max({fmax, std::fabs(ref.fx[i]), std::fabs(ref.fy[i]), std::fabs(ref.fz[i])});
    dv = std::max(
        {dv, std::fabs(a.vx[i] - ref.vx[i]), std::fabs(a.vy[i] - ref.vy[i]), std::fabs(a.vz[i] - ref.vz[i])});
    df = std::max(
        {df, std::fabs(a.fx[i] - ref.fx[i]), std::fabs(a.fy[i] - ref.fy[i]), std::fabs(a.fz[i] - ref.fz[i])});
  }
  d.velocity = dv / vmax;
  d.force = df / fmax;
  return d;
}

// The owner rank of each grain (id order) under the run's current cuts, on rank 0.
std::vector<int> owners(const DistributedDem& run, const dem::ParticleStore& grains) {
  std::vector<int> out(grains.size());
  for (std::size_t i = 0; i < grains.size(); ++i) {
    const int box = run.cuts().box_of(grains.x[i], grains.y[i]);
    out[i] = (box % run.px()) * run.py() + box / run.px();
  }
  return out;
}

struct Case {
  const char* name;
  double width;
  bool periodic;
  double mu_r;
  bool settled;             // start from the settled column (contact histories) instead of the fresh lattice
  dem::Vec3 push{0, 0, 0};  // velocity added to every settled grain, the gate open: a block sliding
};

// Runs `steps` in blocks of `block` on the ranks and in a one-process engine; returns the largest
// difference seen at the ends of the blocks and, for a sliding block, checks that most grains changed
// owners.
Difference compare_with_one_process(const Case& c, std::uint64_t steps, std::uint64_t block,
                                    const DistributedDemOptions& opt = {}) {
  dem::EngineConfig cfg = collapse_config(c.width, c.periodic);
  const dem::MaterialSet mats = materials(c.mu_r);
  const dem::ParticleStore grains = column(c.width, 17);
  const bool root = world_rank() == 0;
  dem::EngineState start = c.settled ? settled_column(cfg, mats, c.width, 17) : dem::EngineState{};
  const bool sliding = c.push.x != 0.0 || c.push.y != 0.0;
  if (sliding) {
    cfg.gate.lift_start = 0.0;  // lifted 50 mm by now: open
    start.gate = cfg.gate;
    for (std::size_t i = 0; i < start.particles.size(); ++i) {
      start.particles.vx[i] += c.push.x;
      start.particles.vy[i] += c.push.y;
    }
  }
  dem::Engine ref = c.settled ? dem::Engine(cfg, mats, start) : dem::Engine(cfg, mats, grains);
  DistributedDem run =
      c.settled ? DistributedDem(MPI_COMM_WORLD, cfg, mats, root ? start : dem::EngineState{}, opt)
                : DistributedDem(MPI_COMM_WORLD, cfg, mats, root ? grains : dem::ParticleStore{}, opt);
  Difference worst;
  std::vector<int> first_owner;
  std::size_t changed_owner = 0, contacts = 0;
  for (std::uint64_t done = 0; done < steps; done += block) {
    ref.run(block);
    run.run(block);
    EXPECT_EQ(run.time(), ref.time());
    const dem::ParticleStore got = run.gather_grains();
    if (root) {
      const dem::ParticleStore want = in_id_order(ref.particles());
      EXPECT_EQ(got.size(), want.size());
      if (got.size() != want.size()) break;
      const Difference d = difference(got, want);
      worst.position = std::max(worst.position, d.position);
      worst.velocity = std::max(worst.velocity, d.velocity);
      worst.force = std::max(worst.force, d.force);
      const std::vector<int> o = owners(run, got);
      if (first_owner.empty()) first_owner = o;
      changed_owner = 0;
      for (std::size_t i = 0; i < o.size(); ++i) changed_owner += o[i] != first_owner[i] ? 1 : 0;
      contacts = std::max(contacts, parallel::contact_records(ref.capture_state()).size());
    }
  }
  if (root) {
    std::printf(
        "%s on %d ranks (%d x %d), %zu grains, up to %zu touching contacts: %llu migrations, %zu grains "
        "changed owner, worst imbalance %.3f; max |dx| / d %.2e, |dv| / v_max %.2e, |dF| / F_max %.2e\n",
        c.name, run.ranks(), run.px(), run.py(), grains.size(), contacts,
        static_cast<unsigned long long>(run.stats().migrations), changed_owner, run.stats().worst_imbalance,
        worst.position, worst.velocity, worst.force);
    if (run.ranks() > 1 && sliding) {
      EXPECT_GT(changed_owner, grains.size() / 4) << "the test must move grains across the cuts";
    }
  }
  EXPECT_GT(run.stats().migrations, 10U);
  // The migration test keeps every grain within skin / 2 of where it was at the last migration, so an
  // engine rebuilds only at the migrations (each one's forced rebuild), never on its own displacement test.
  if (const dem::Engine* e = run.local_engine()) {
    EXPECT_LE(e->stats().rebuilds, run.stats().migrations + (c.settled ? 0 : 1))
        << "an engine rebuilt between two migrations";
  }
  return worst;
}

// Tolerances of the comparisons with one process. A rank sums a grain's contact forces in another order
// than one process (its engine's slot order), a difference of 1e-16 relative that a dense colliding pack
// amplifies about tenfold every 300 steps (measured from the settled column: 1e-13 after 600 steps,
// 1e-11 after 1000, 1e-7 after 2000, O(1) after 4000: the run is chaotic). Over the 800 steps compared
// here: |dx| / d <= 1e-9 and |dF| / F_max <= 1e-6. A history dropped once is 1e-1 (the test below).
constexpr double kPositionTolerance = 1e-9;
constexpr double kForceTolerance = 1e-6;

void expect_agrees_with_one_process(const Case& c, std::uint64_t steps, std::uint64_t block,
                                    const DistributedDemOptions& opt = {}) {
  const Difference d = compare_with_one_process(c, steps, block, opt);
  EXPECT_LT(d.position, kPositionTolerance);
  EXPECT_LT(d.force, kForceTolerance);
}

}  // namespace

// The transfer format alone: an engine's state taken apart into grain and contact records and put back
// resumes an engine whose next steps agree with the original's to rounding (the resumed one sums each
// grain's contacts in another slot order), and every touching contact keeps its history.
TEST(GrainTransfer, AStateTakenApartAndPutBackResumesTheSameRun) {
  const dem::EngineConfig cfg = collapse_config(0.004, true);
  const dem::MaterialSet mats = materials(0.1);
  dem::Engine a(cfg, mats, settled_column(cfg, mats, 0.004, 5));
  a.run(300);  // the gate lifting, the column starting to spread
  const dem::EngineState s = a.capture_state();
  std::vector<double> buffer;
  parallel::GrainSet set = parallel::grain_set_of(s);
  ASSERT_GT(set.contacts.size(), 100U);
  // Through the packed records, in reverse order.
  parallel::GrainSet unpacked;
  unpacked.wall_slots = set.wall_slots;
  for (std::size_t i = set.grains.size(); i-- > 0;)
    parallel::append_grain(set.grains, i, set.wall.data() + i * set.wall_slots, set.wall_slots, buffer);
  for (const auto& c : set.contacts) parallel::append_contact(c, buffer);
  const double* in = buffer.data();
  for (std::size_t i = 0; i < set.grains.size(); ++i) in = parallel::read_grain(in, unpacked);
  for (std::size_t k = 0; k < set.contacts.size(); ++k) {
    unpacked.contacts.emplace_back();
    in = parallel::read_contact(in, unpacked.contacts.back());
  }
  ASSERT_EQ(in, buffer.data() + buffer.size());
  std::size_t expected = set.contacts.size() * parallel::kContactValues;
  std::size_t touched = 0;
  for (std::size_t i = 0; i < set.grains.size(); ++i) {
    std::size_t walls = 0;
    for (std::size_t w = 0; w < set.wall_slots; ++w)
      walls += set.wall[i * set.wall_slots + w].empty() ? 0 : 1;
    expected += parallel::grain_record_size(false, walls);
    touched += walls;
  }
  EXPECT_EQ(buffer.size(), expected);
  EXPECT_GT(touched, 20U);  // the floor, the end wall and the gate hold histories, and they travel
  const std::size_t n = set.grains.size(), ws = set.wall_slots;  // unpacked holds them in reverse order
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t w = 0; w < ws; ++w)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(unpacked.wall[(n - 1 - i) * ws + w].shear[c], set.wall[i * ws + w].shear[c]) << i;
  // The same grains gathered array by array (append_grains_at, the migration's way): what the records give.
  parallel::GrainSet gathered;
  std::vector<std::uint32_t> reversed(n);
  for (std::size_t i = 0; i < n; ++i) reversed[i] = static_cast<std::uint32_t>(n - 1 - i);
  parallel::append_grains_at(set.grains, reversed, gathered);
  const dem::ParticleStore &g = gathered.grains, &u = unpacked.grains;
  for (const auto member : {&dem::ParticleStore::x, &dem::ParticleStore::vy, &dem::ParticleStore::wz,
                            &dem::ParticleStore::fx, &dem::ParticleStore::tz, &dem::ParticleStore::ez,
                            &dem::ParticleStore::radius, &dem::ParticleStore::inv_inertia})
    EXPECT_EQ(g.*member, u.*member);
  EXPECT_EQ(g.id, u.id);
  EXPECT_EQ(g.type, u.type);
  EXPECT_EQ(g.color, u.color);
  // Records without wall histories (an output's gather), in reverse slot order, read straight into id order;
  // a set whose ids are not 0 .. n - 1 is refused.
  std::vector<double> plain;
  for (std::size_t i = n; i-- > 0;) parallel::append_grain(set.grains, i, nullptr, 0, plain);
  dem::ParticleStore by_id;
  ASSERT_TRUE(parallel::read_grains_at_their_ids(plain.data(), n, false, by_id));
  const dem::ParticleStore want = in_id_order(set.grains);
  for (const auto member : {&dem::ParticleStore::x, &dem::ParticleStore::vz, &dem::ParticleStore::wy,
                            &dem::ParticleStore::fx, &dem::ParticleStore::radius, &dem::ParticleStore::mass})
    EXPECT_EQ(by_id.*member, want.*member);
  EXPECT_EQ(by_id.id, want.id);
  EXPECT_EQ(by_id.color, want.color);
  std::vector<double> without_id0;
  for (std::size_t i = n; i-- > 0;)
    if (set.grains.id[i] != 0) parallel::append_grain(set.grains, i, nullptr, 0, without_id0);
  EXPECT_FALSE(parallel::read_grains_at_their_ids(without_id0.data(), n - 1, false, by_id))
      << "ids 1 .. n - 1";
  dem::Engine b(cfg, mats, parallel::engine_state_of(unpacked, s));
  EXPECT_EQ(b.time(), a.time());
  a.run(200);
  b.run(200);
  const Difference d = difference(in_id_order(b.particles()), in_id_order(a.particles()));
  // Rounding only (kPositionTolerance below); a lost history changes the force by 10 % or more.
  EXPECT_LT(d.position, 1e-9);
  EXPECT_LT(d.force, 1e-6);
  const auto ca = parallel::contact_records(a.capture_state());
  const auto cb = parallel::contact_records(b.capture_state());
  ASSERT_EQ(ca.size(), cb.size());
  double worst = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < ca.size(); ++k) {
    ASSERT_EQ(ca[k].a, cb[k].a);
    ASSERT_EQ(ca[k].b, cb[k].b);
    for (int c = 0; c < 3; ++c) {
      worst = std::max(worst, std::fabs(ca[k].history.shear[c] - cb[k].history.shear[c]));
      scale = std::max(scale, std::fabs(ca[k].history.shear[c]));
    }
  }
  EXPECT_LT(worst, 1e-7 * scale);
}

// The tolerance of the comparisons below means something: the same run with the contact histories dropped
// once (what a migration that forgot them would do) differs from the reference far beyond it.
TEST(DistributedDem, DroppingTheContactHistoriesOnceIsFarOutsideTheTolerance) {
  const dem::EngineConfig cfg = collapse_config(0.004, true);
  const dem::MaterialSet mats = materials(0.0);
  const dem::EngineState settled = settled_column(cfg, mats, 0.004, 17);
  dem::Engine ref(cfg, mats, settled);
  dem::EngineState s = settled;
  for (auto& h : s.nl_history) h = dem::ContactHistory{};
  dem::Engine forgot(cfg, mats, s);
  ref.run(800);
  forgot.run(800);
  const Difference d = difference(in_id_order(forgot.particles()), in_id_order(ref.particles()));
  std::printf("histories dropped once: |dx| / d %.2e, |dF| / F_max %.2e\n", d.position, d.force);
  EXPECT_GT(d.force, 1e-3);
  EXPECT_GT(d.position, 1e-6);
}

TEST(DistributedDem, AFreshLatticeFallingAndLandingAgreesWithOneProcess) {
  expect_agrees_with_one_process({"fresh lattice, periodic slab", 0.004, true, 0.0, false}, 2400, 400);
}

// A settled block of touching grains pushed at (1, 0.5) m/s over the floor of a periodic slab: in 800 steps
// (7 mm) most grains cross the x cuts with their contact and floor histories (and the y cuts, wrapping in
// y, where there are any); the cuts stay where they were placed.
TEST(DistributedDem, ASlidingBlockCarriesItsHistoriesAcrossTheCuts) {
  DistributedDemOptions opt;
  opt.recut_every = 0;
  if (parallel::testing::world_size() == 4) opt.px = opt.py = 2;
  expect_agrees_with_one_process(
      {"sliding block, periodic", 0.006, true, 0.1, true, dem::Vec3{1.0, 0.5, 0.0}}, 800, 100, opt);
}

TEST(DistributedDem, AWalledCollapseWithRollingFrictionAgreesWithOneProcess) {
  expect_agrees_with_one_process({"collapse, side walls, mu_r 0.1", 0.005, false, 0.1, true}, 800, 100);
}

// Cuts along y where the rank count allows (2 x 2 on 4 ranks, 1 x 2 on 2): boxes across a walled tank.
bool cuts_across(DistributedDemOptions& opt) {
  const int ranks = parallel::testing::world_size();
  opt.px = ranks / 2;
  opt.py = 2;
  return ranks == 2 || ranks == 4;
}

TEST(DistributedDem, CutsAcrossTheTankAgreeWithOneProcess) {
  DistributedDemOptions opt;
  if (!cuts_across(opt)) GTEST_SKIP() << "needs 2 or 4 ranks";
  expect_agrees_with_one_process({"collapse, walls, cuts across", 0.005, false, 0.1, true}, 800, 100, opt);
}

// The ranks against the same run on one rank (MPI_COMM_SELF on rank 0), through the collapse until long
// after the one-process engine's rounding differences have grown to O(1). Every rank's engine holds its
// grains in the global (cell, id) order's subsequence after each migration, and cuts its force loop on the
// cell grid's x slices (neighbor_list.hpp, chunks()): a grain's sums come in the same order on every rank
// count, so the runs are bitwise the same, which makes the test sensitive to one wrong bit of a ghost's
// state or of a migrated history.
struct BitwiseRun {
  dem::ParticleStore grains;  // gathered on rank 0
  std::size_t chunks = 0;     // the local engine's force-loop chunks at the end
  bool on_slices = false;     // ... cut on the cell slices
};

BitwiseRun bitwise_case(MPI_Comm comm, const Case& c, std::uint64_t steps, const DistributedDemOptions& opt,
                        DistributedDemStats* stats) {
  const dem::EngineConfig cfg = collapse_config(c.width, c.periodic);
  const dem::MaterialSet mats = materials(c.mu_r);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  DistributedDem run =
      c.settled
          ? DistributedDem(comm, cfg, mats,
                           rank == 0 ? settled_column(cfg, mats, c.width, 41) : dem::EngineState{}, opt)
          : DistributedDem(comm, cfg, mats, rank == 0 ? column(c.width, 41) : dem::ParticleStore{}, opt);
  run.run(steps);
  if (stats) *stats = run.stats();
  BitwiseRun out;
  if (run.local_engine()) {
    out.chunks = run.local_engine()->neighbors().chunks();
    out.on_slices = run.local_engine()->neighbors().chunks_follow_slices();
  }
  out.grains = run.gather_grains();
  return out;
}

// Returns the one-rank engine's chunk count (0 on the other ranks).
std::size_t expect_bitwise_across_rank_counts(const Case& c, std::uint64_t steps,
                                              const DistributedDemOptions& opt) {
  DistributedDemStats stats;
  const BitwiseRun many = bitwise_case(MPI_COMM_WORLD, c, steps, opt, &stats);
  if (world_rank() != 0) return 0;
  const BitwiseRun one = bitwise_case(MPI_COMM_SELF, c, steps, {}, nullptr);
  EXPECT_TRUE(one.on_slices) << "the one-rank engine's chunks are not the cell slices";
  std::size_t differ = 0;
  const dem::ParticleStore &a = one.grains, &b = many.grains;
  for (std::size_t i = 0; i < a.size(); ++i)
    differ += a.x[i] != b.x[i] || a.vz[i] != b.vz[i] || a.fx[i] != b.fx[i] || a.wy[i] != b.wy[i] ? 1 : 0;
  std::printf(
      "%s, %llu steps on %d ranks against 1: %llu migrations, worst imbalance %.3f, %zu of %zu grains "
      "differ (one rank's force loop: %zu chunks)\n",
      c.name, static_cast<unsigned long long>(steps), parallel::testing::world_size(),
      static_cast<unsigned long long>(stats.migrations), stats.worst_imbalance, differ, a.size(), one.chunks);
  EXPECT_EQ(differ, 0U);
  return one.chunks;
}

TEST(DistributedDem, ASmallWalledCollapseIsBitwiseTheSameOnAnyRankCount) {
  expect_bitwise_across_rank_counts({"collapse, side walls, mu_r 0.1", 0.005, false, 0.1, true}, 5000, {});
}

TEST(DistributedDem, SmallRunsWithCutsAcrossAWalledTankAreBitwiseTheSameAsOneRank) {
  DistributedDemOptions opt;
  if (!cuts_across(opt)) GTEST_SKIP() << "needs 2 or 4 ranks";
  expect_bitwise_across_rank_counts({"collapse, side walls, cuts across", 0.005, false, 0.1, true}, 5000,
                                    opt);
}

// On 2 x 2 boxes the cuts that follow the work are placed per slab (DistributedDemOptions::cuts_per_slab):
// each x slab's own y plane. Two blocks of the column in a 20 mm walled tank, the back one against the wall
// at y = 0 and the front one against the wall at y = 20 mm, put the slabs' planes far apart (the brick's
// would lie between the blocks). The boxes of one slab then meet both boxes of the other along the cut
// between the slabs, and their ghosts and migrations must still give the one-rank run bitwise.
TEST(DistributedDem, CutsPerSlabGiveEachSlabItsOwnPlaneAndTheSameRunAsOneRank) {
  if (parallel::testing::world_size() != 4) GTEST_SKIP() << "needs 4 ranks (2 x 2 boxes)";
  constexpr double width = 0.02;
  const dem::EngineConfig cfg = collapse_config(width, false);
  const dem::MaterialSet mats = materials(0.1);
  auto blocks = [&] {
    const dem::ParticleStore all = column(width, 41);
    dem::ParticleStore p;
    for (std::size_t i = 0; i < all.size(); ++i) {
      const bool back = all.x[i] < 0.5 * kColumnLength;
      if (back ? all.y[i] < 0.008 : all.y[i] > 0.012)
        p.add(all.id[i], {all.x[i], all.y[i], all.z[i]}, all.radius[i], 2500.0);
    }
    return p;
  };
  DistributedDemOptions opt;
  opt.px = opt.py = 2;
  ASSERT_TRUE(opt.cuts_per_slab);
  constexpr std::uint64_t steps = 3000;
  DistributedDem many(MPI_COMM_WORLD, cfg, mats, world_rank() == 0 ? blocks() : dem::ParticleStore{}, opt);
  many.run(steps);
  const dem::DomainCuts& cuts = many.cuts();
  ASSERT_TRUE(cuts.per_slab());
  EXPECT_LT(cuts.slab_y[0][1], 0.008) << "the back slab's plane";
  EXPECT_GT(cuts.slab_y[1][1], 0.012) << "the front slab's plane";
  const dem::ParticleStore b = many.gather_grains();
  if (world_rank() != 0) return;
  DistributedDem one(MPI_COMM_SELF, cfg, mats, blocks(), {});
  one.run(steps);
  const dem::ParticleStore a = one.gather_grains();
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    differ += a.x[i] != b.x[i] || a.vz[i] != b.vz[i] || a.fx[i] != b.fx[i] || a.wy[i] != b.wy[i] ? 1 : 0;
  std::printf(
      "two blocks, %llu steps on 2 x 2 boxes per slab (planes %.4f, %.4f m) against 1 rank: %llu "
      "migrations, worst imbalance %.3f, %zu of %zu grains differ\n",
      static_cast<unsigned long long>(steps), cuts.slab_y[0][1], cuts.slab_y[1][1],
      static_cast<unsigned long long>(many.stats().migrations), many.stats().worst_imbalance, differ,
      a.size());
  EXPECT_EQ(differ, 0U);
}

// A column four times as wide (1768 grains), whose engines hold many chunks of unequal sizes on every rank
// count: with runs of equal rows instead of the slices (DistributedDemOptions::chunks_on_cell_slices = false)
// the ranks' sums come in other orders and most grains differ within these steps.
TEST(DistributedDem, AWiderWalledCollapseIsBitwiseTheSameOnAnyRankCount) {
  const std::size_t chunks = expect_bitwise_across_rank_counts(
      {"collapse, side walls, 1768 grains", 0.02, false, 0.1, true}, 3000, {});
  if (world_rank() == 0) {
    EXPECT_GT(chunks, 4U) << "the case no longer spans many chunks";
  }
}

TEST(DistributedDem, ASmallFallingLatticeIsBitwiseTheSameOnAnyRankCount) {
  expect_bitwise_across_rank_counts({"fresh lattice, periodic slab", 0.004, true, 0.0, false}, 8000, {});
}

// pack_column's restore on ranks counts the grains at or above its speed threshold over all ranks: the counts
// of a falling column (most grains moving, each at its own speed) against the gathered grains counted on one.
TEST(DistributedDem, TheGrainsAtOrAboveASpeedAreCountedOverAllRanks) {
  const dem::EngineConfig cfg = collapse_config(0.005, false);
  DistributedDem run(MPI_COMM_WORLD, cfg, materials(0.1),
                     world_rank() == 0 ? column(0.005, 41) : dem::ParticleStore{}, {});
  run.run(1500);
  const double vmax = run.max_speed();
  const double speeds[] = {0.0, 0.25 * vmax, 0.5 * vmax, 0.9 * vmax, 2.0 * vmax};
  std::uint64_t counted[5];
  for (int k = 0; k < 5; ++k) counted[k] = run.grains_faster_than(speeds[k]);
  const dem::ParticleStore g = run.gather_grains();
  if (world_rank() != 0) return;
  for (int k = 0; k < 5; ++k) {
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < g.size(); ++i)
      n += g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i] >= speeds[k] * speeds[k] ? 1 : 0;
    EXPECT_EQ(counted[k], n) << "at " << speeds[k] << " m/s";
  }
  EXPECT_EQ(counted[0], g.size());
  EXPECT_EQ(counted[4], 0u);
  EXPECT_GT(counted[2], 0u);        // the case tells counts apart: some grains above half the top speed ...
  EXPECT_LT(counted[2], g.size());  // ... and some below it
  std::printf("%zu grains on %d ranks, top speed %.3e m/s: %llu at or above half of it\n", g.size(),
              parallel::testing::world_size(), vmax, static_cast<unsigned long long>(counted[2]));
}

// The packing's quench on the ranks (DistributedDem::quench_grains, each rank's grains, owned and ghosts):
// a ghost holds its owner's velocity and force after every step, so the ranks stop the grains one rank stops
// and the run stays bitwise one rank's. The settled column against its gate, quenched every 10 steps for
// 1000 steps while the gate lifts and the column starts to flow.
TEST(DistributedDem, TheQuenchOnTheRanksStopsTheGrainsOneRankStops) {
  const dem::EngineConfig cfg = collapse_config(0.005, false);
  const dem::MaterialSet mats = materials(0.1);
  auto quenched = [&](MPI_Comm comm, std::size_t& stopped_last) {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    DistributedDem run(comm, cfg, mats, rank == 0 ? settled_column(cfg, mats, 0.005, 41) : dem::EngineState{},
                       {});
    for (int k = 0; k < 100; ++k) {
      run.run(10);
      run.quench_grains();
    }
    dem::ParticleStore g = run.gather_grains();
    stopped_last = 0;
    for (std::size_t i = 0; i < g.size(); ++i) stopped_last += g.vx[i] == 0.0 && g.vz[i] == 0.0 ? 1 : 0;
    return g;
  };
  std::size_t stopped_many = 0, stopped_one = 0;
  const dem::ParticleStore many = quenched(MPI_COMM_WORLD, stopped_many);
  if (world_rank() != 0) return;
  const dem::ParticleStore one = quenched(MPI_COMM_SELF, stopped_one);
  ASSERT_EQ(one.size(), many.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < one.size(); ++i)
    differ += one.x[i] != many.x[i] || one.vz[i] != many.vz[i] || one.wy[i] != many.wy[i] ? 1 : 0;
  std::printf(
      "%zu grains quenched every 10 steps on %d ranks: %zu stopped at the last quench (one rank %zu), %zu "
      "differ\n",
      one.size(), parallel::testing::world_size(), stopped_many, stopped_one, differ);
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(stopped_many, stopped_one);
  EXPECT_GT(stopped_one, 0u);          // the quench acted ...
  EXPECT_LT(stopped_one, one.size());  // ... on some grains, not all
}

// The pairs of two ghosts are left out of every rank's list (DistributedDemOptions::ghost_pairs_left_out):
// the same run with them evaluated gives bitwise the same grains, and its lists hold exactly those pairs
// more.
TEST(DistributedDem, LeavingOutThePairsOfTwoGhostsChangesNoGrainAndShortensTheLists) {
  const dem::EngineConfig cfg = collapse_config(0.005, false);
  const dem::MaterialSet mats = materials(0.1);
  const bool root = world_rank() == 0;
  const dem::EngineState start = settled_column(cfg, mats, 0.005, 29);
  DistributedDemOptions in_opt;
  in_opt.ghost_pairs_left_out = false;
  DistributedDem out(MPI_COMM_WORLD, cfg, mats, root ? start : dem::EngineState{});
  DistributedDem in(MPI_COMM_WORLD, cfg, mats, root ? start : dem::EngineState{}, in_opt);
  out.run(2000);
  in.run(2000);
  EXPECT_EQ(out.stats().migrations, in.stats().migrations);
  const dem::ParticleStore a = out.gather_grains(), b = in.gather_grains();
  if (root) {
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.vz, b.vz);
    EXPECT_EQ(a.fx, b.fx);
    EXPECT_EQ(a.wy, b.wy);
  }
  // Both engines hold the same grains in the same slots: the lists differ by the pairs of two ghosts.
  double counts[3] = {0.0, 0.0, 0.0};  // entries left out, entries kept, pairs of two ghosts in the full list
  if (out.local_engine() && in.local_engine()) {
    const dem::NeighborList &kept = out.local_engine()->neighbors(), &full = in.local_engine()->neighbors();
    const std::vector<std::uint8_t>& ghost = out.local_engine()->ghost_grains();
    ASSERT_EQ(out.local_engine()->particles().id, in.local_engine()->particles().id);
    ASSERT_EQ(ghost.size(), out.local_engine()->particles().size());
    EXPECT_TRUE(in.local_engine()->ghost_grains().empty());
    for (std::size_t i = 0; i < kept.rows(); ++i)
      for (std::uint32_t k = kept.begin(i); k < kept.end(i); ++k)
        EXPECT_FALSE(ghost[i] && ghost[kept.neighbor(k)]) << "a pair of two ghosts is in the list";
    for (std::size_t i = 0; i < full.rows(); ++i)
      for (std::uint32_t k = full.begin(i); k < full.end(i); ++k)
        counts[2] += ghost[i] && ghost[full.neighbor(k)] ? 1.0 : 0.0;
    counts[0] = static_cast<double>(full.entries()) - static_cast<double>(kept.entries());
    counts[1] = static_cast<double>(kept.entries());
  }
  MPI_Allreduce(MPI_IN_PLACE, counts, 3, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  if (root)
    std::printf("pairs of two ghosts on %d ranks: %.0f left out of %.0f list entries\n", out.ranks(),
                counts[0], counts[0] + counts[1]);
  EXPECT_EQ(counts[0], counts[2]);
  if (out.ranks() > 1) {
    EXPECT_GT(counts[0], 0.0) << "no pair of two ghosts was left out";
  }
}

// A migration in place (DistributedDemOptions::migration_in_place: a rank keeps what it still holds and
// receives only what it lacked) gives bitwise what the full migration gives: the same grains with the same
// held-force values (set on the owned grains between two runs, so a ghost's copy is stale where its owner
// changes), the same wall and contact histories, the same lists; and it sends fewer grain records.
TEST(DistributedDem, AMigrationInPlaceChangesNothingAndSendsOnlyWhatARankLacked) {
  const dem::EngineConfig cfg = collapse_config(0.005, false);
  const dem::MaterialSet mats = materials(0.1);
  const bool root = world_rank() == 0;
  const dem::EngineState start = settled_column(cfg, mats, 0.005, 31);
  DistributedDemOptions in_place, full;
  in_place.held_force = full.held_force = true;
  full.migration_in_place = false;
  DistributedDem a(MPI_COMM_WORLD, cfg, mats, root ? start : dem::EngineState{}, in_place);
  DistributedDem b(MPI_COMM_WORLD, cfg, mats, root ? start : dem::EngineState{}, full);
  // A drag towards a slow drift, relaxing in 0.2 s, on the owned grains only (as the coupling on ranks sets
  // it).
  auto hold = [](DistributedDem& d) {
    if (!d.local_engine()) return;
    dem::ParticleStore& p = d.local_engine()->particles();
    for (const std::uint32_t s : d.owned_slots()) {
      p.held_beta[s] = 5.0 * p.mass[s];
      p.held_ux[s] = 0.01 * static_cast<double>(p.id[s] % 7);
    }
  };
  for (int period = 0; period < 4; ++period) {
    hold(a);
    hold(b);
    a.run(500);
    b.run(500);
  }
  EXPECT_EQ(a.stats().migrations, b.stats().migrations);
  EXPECT_GT(a.stats().migrations, 3U) << "too few migrations to test";
  const dem::EngineState sa = a.gather_state(), sb = b.gather_state();
  if (root) {
    EXPECT_EQ(sa.particles.id, sb.particles.id);
    EXPECT_EQ(sa.particles.x, sb.particles.x);
    EXPECT_EQ(sa.particles.vz, sb.particles.vz);
    EXPECT_EQ(sa.particles.fx, sb.particles.fx);
    EXPECT_EQ(sa.particles.wy, sb.particles.wy);
    EXPECT_EQ(sa.particles.held_ux, sb.particles.held_ux);
    EXPECT_EQ(sa.particles.held_impulse_x, sb.particles.held_impulse_x);
    ASSERT_EQ(sa.wall_history.size(), sb.wall_history.size());
    EXPECT_EQ(0, std::memcmp(sa.wall_history.data(), sb.wall_history.data(),
                             sa.wall_history.size() * sizeof(dem::ContactHistory)));
    const auto ca = parallel::contact_records(sa), cb = parallel::contact_records(sb);
    ASSERT_EQ(ca.size(), cb.size());
    EXPECT_GT(ca.size(), 0U);
    for (std::size_t k = 0; k < ca.size(); ++k) {
      ASSERT_EQ(ca[k].a, cb[k].a);
      ASSERT_EQ(ca[k].b, cb[k].b);
      ASSERT_EQ(0, std::memcmp(&ca[k].history, &cb[k].history, sizeof(dem::ContactHistory)));
    }
  }
  // Every rank's engine: the same grains in the same slots, the same list.
  ASSERT_EQ(a.local_engine() != nullptr, b.local_engine() != nullptr);
  if (a.local_engine()) {
    const dem::Engine &ea = *a.local_engine(), &eb = *b.local_engine();
    EXPECT_EQ(ea.particles().id, eb.particles().id);
    EXPECT_EQ(ea.ghost_grains(), eb.ghost_grains());
    ASSERT_EQ(ea.neighbors().rows(), eb.neighbors().rows());
    ASSERT_EQ(ea.neighbors().entries(), eb.neighbors().entries());
    for (std::size_t i = 0; i < ea.neighbors().rows(); ++i)
      ASSERT_EQ(ea.neighbors().end(i), eb.neighbors().end(i));
  }
  double sent[2] = {static_cast<double>(a.stats().migration_grains_sent),
                    static_cast<double>(b.stats().migration_grains_sent)};
  MPI_Allreduce(MPI_IN_PLACE, sent, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  if (root)
    std::printf("migration on %d ranks: %.0f grain records sent in place, %.0f by the full migration\n",
                a.ranks(), sent[0], sent[1]);
  if (a.ranks() == 1) {
    EXPECT_EQ(sent[0], 0.0);
  } else {
    EXPECT_GT(sent[0], 0.0) << "no grain changed hands";
    EXPECT_LT(sent[0], 0.5 * sent[1]);
  }
}

TEST(DistributedDem, SameRanksAndThreadsAreBitwiseReproducibleAndTwoThreadsARankGiveTheSameBits) {
  const dem::EngineConfig cfg = collapse_config(0.004, true);
  const dem::MaterialSet mats = materials(0.1);
  const dem::ParticleStore grains = column(0.004, 23);
  const bool root = world_rank() == 0;
  DistributedDem a(MPI_COMM_WORLD, cfg, mats, root ? grains : dem::ParticleStore{});
  DistributedDem b(MPI_COMM_WORLD, cfg, mats, root ? grains : dem::ParticleStore{});
  a.run(1500);
  b.run(1500);
  const dem::ParticleStore pa = a.gather_grains(), pb = b.gather_grains();
  EXPECT_EQ(pa.x, pb.x);
  EXPECT_EQ(pa.vz, pb.vz);
  EXPECT_EQ(pa.fx, pb.fx);
  EXPECT_EQ(pa.wy, pb.wy);
  EXPECT_EQ(a.kinetic_energy(), b.kinetic_energy());
  // Two OpenMP threads on every rank: the same bits as one (each rank's force loop cut on the cell grid's
  // slices sums every grain's terms in one order whatever the threads, engine.hpp).
  dem::EngineConfig two_threads = cfg;
  two_threads.threads = 2;
  DistributedDem c(MPI_COMM_WORLD, two_threads, mats, root ? grains : dem::ParticleStore{});
  c.run(1500);
  const dem::ParticleStore pc = c.gather_grains();
  EXPECT_EQ(pa.x, pc.x);
  EXPECT_EQ(pa.vz, pc.vz);
  EXPECT_EQ(pa.fx, pc.fx);
  EXPECT_EQ(pa.wy, pc.wy);
  EXPECT_EQ(a.stats().migrations, c.stats().migrations);
}

// A state gathered from the ranks resumes on one process and on the ranks; both continue the run (to
// rounding), with every touching contact's history.
TEST(DistributedDem, AGatheredStateResumesOnOneProcessAndOnTheRanks) {
  const dem::EngineConfig cfg = collapse_config(0.005, false);
  const dem::MaterialSet mats = materials(0.1);
  const dem::ParticleStore grains = column(0.005, 29);
  const bool root = world_rank() == 0;
  DistributedDem first(MPI_COMM_WORLD, cfg, mats,
                       root ? settled_column(cfg, mats, 0.005, 29) : dem::EngineState{});
  first.run(800);
  const dem::EngineState saved = first.gather_state();
  // The saved state through its binary format, as a checkpoint file would hold it.
  dem::EngineState reread;
  if (root) {
    reread = dem::decode_engine_state(dem::encode_engine_state(saved));
    EXPECT_EQ(reread.particles.size(), grains.size());
    EXPECT_GT(parallel::contact_records(reread).size(), 100U);
  }
  DistributedDem resumed(MPI_COMM_WORLD, cfg, mats, reread);
  first.run(500);
  resumed.run(500);
  EXPECT_EQ(resumed.time(), first.time());
  const dem::ParticleStore a = first.gather_grains(), b = resumed.gather_grains();
  if (root) {
    dem::Engine one(cfg, mats, reread);
    one.run(500);
    const Difference on_ranks = difference(b, a);
    const Difference on_one = difference(in_id_order(one.particles()), a);
    std::printf("resumed on %d ranks: |dx| / d %.2e |dF| / F_max %.2e; on one process: %.2e %.2e\n",
                resumed.ranks(), on_ranks.position, on_ranks.force, on_one.position, on_one.force);
    EXPECT_LT(on_ranks.position, 1e-6);
    EXPECT_LT(on_ranks.force, 1e-4);
    EXPECT_LT(on_one.position, 1e-6);
    EXPECT_LT(on_one.force, 1e-4);
  }
}

TEST(DistributedDem, AGrainLeavingTheDomainIsReportedOnEveryRank) {
  dem::EngineConfig cfg = collapse_config(0.004, true);
  cfg.tank.height = 0.02;
  const dem::MaterialSet mats = materials(0.0);
  dem::ParticleStore grains = column(0.004, 31);
  const std::size_t top = grains.size() - 1;
  grains.set_velocity(top, {0.0, 0.0, 20.0});  // leaves the 20 mm tracked height within 300 steps
  const bool root = world_rank() == 0;
  DistributedDem run(MPI_COMM_WORLD, cfg, mats, root ? grains : dem::ParticleStore{});
  std::string message;
  try {
    run.run(3000);
  } catch (const dem::ParticleLostError& e) {
    message = e.what();
    EXPECT_EQ(e.event().id, grains.id[top]);
  }
  EXPECT_NE(message.find("above the tracked height"), std::string::npos) << message;
}

TEST(DistributedDem, ARankGridThatDoesNotFitIsRefusedOnEveryRank) {
  const dem::EngineConfig cfg = collapse_config(0.004, true);
  DistributedDemOptions opt;
  opt.px = parallel::testing::world_size();
  opt.py = 2;  // px py is twice the rank count
  std::string message;
  try {
    DistributedDem run(MPI_COMM_WORLD, cfg, materials(0.0),
                       world_rank() == 0 ? column(0.004, 3) : dem::ParticleStore{}, opt);
  } catch (const std::invalid_argument& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("is not the"), std::string::npos) << message;
}
