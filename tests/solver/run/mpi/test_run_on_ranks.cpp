// A job run on MPI ranks (run_on_ranks.hpp) against the same job run as one process: the tiny dry D1
// collapse with the periodic slab and with side walls, a checkpoint written on 2 ranks resumed on every rank
// of the run and on one process, the dam break (its fluid on the ranks) with checkpoints both ways, and the
// refusal of what does not run on ranks. Run by mpirun on 2–4 ranks.
//
// The one-process run (`Engine::run`, which reorders its grains at its own list rebuilds) and the DEM on
// ranks sum a grain's contact terms in different orders (docs/parallel.md "Determinism"; the DEM on ranks is
// bitwise the same on any rank count and rank grid), so the equivalence with one process asserted here is
// statistical: the runout series on R ranks stays within the spread of the packing seeds of the one-process
// run, and so do the kinetic energy and the balances (the potential energy, the x momentum and the energy
// dissipated). One rank runs the one-process code itself (bitwise).
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/run_on_ranks.hpp"

namespace grainflow::run {
namespace {

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

// A directory of this test process group (rank 0's pid, shared with the other ranks).
std::filesystem::path work_dir() {
  static const std::filesystem::path dir = [] {
    long pid = world_rank() == 0 ? static_cast<long>(::getpid()) : 0L;
    MPI_Bcast(&pid, 1, MPI_LONG, 0, MPI_COMM_WORLD);
    auto d = std::filesystem::temp_directory_path() /
             ("grainflow-ranks-" + std::to_string(pid) + "-np" + std::to_string(world_size()));
    if (world_rank() == 0) std::filesystem::create_directories(d);
    MPI_Barrier(MPI_COMM_WORLD);
    return d;
  }();
  return dir;
}

// fn on rank 0 while the others wait without spinning a core (they share this machine's two).
template <class F>
void on_root(F&& fn) {
  if (world_rank() == 0) fn();
  MPI_Request request;
  MPI_Ibarrier(MPI_COMM_WORLD, &request);
  for (int done = 0; !done;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

api::JobSpec tiny_d1(bool walls, int seed, double end_T) {
  std::vector<std::string> sets = {"numerics.end_T=" + std::to_string(end_T),
                                   "numerics.seed=" + std::to_string(seed), "numerics.threads=1"};
  if (walls) sets.push_back("tank.sides=walls");
  api::SpecRequest request{"D1", "tiny", nullptr, sets, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  spec.output.snapshot_interval_T = 1.0;
  return spec;
}

RunOptions options_for(const std::string& name) {
  RunOptions o;
  o.output = work_dir() / (name + ".h5");
  o.threads = 1;
  o.packing_cache_dir = GRAINFLOW_TEST_CACHE;
  return o;
}

struct Series {
  std::vector<double> T, front, energy, potential, momentum_x;
  // The energy the grains have lost since the first row, E(0) - E(t) with E = E_k + E_p: what the contacts
  // dissipated, less the lifting gate's work.
  double lost_energy() const {
    return energy.empty() ? 0.0 : energy.front() + potential.front() - energy.back() - potential.back();
  }
};
Series read_series(const std::filesystem::path& path) {
  io::ResultReader r(path);
  return {r.series("T"), r.series("front_x"), r.series("kinetic_energy"), r.series("potential_energy"),
          r.series("momentum_x")};
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

// Removes this process group's directory when the tests are done.
class RemoveWorkDir : public testing::Environment {
 public:
  void TearDown() override {
    const auto dir = work_dir();
    MPI_Barrier(MPI_COMM_WORLD);
    if (world_rank() == 0) std::filesystem::remove_all(dir);
  }
};
[[maybe_unused]] const auto* const remove_work_dir = testing::AddGlobalTestEnvironment(new RemoveWorkDir);

constexpr double end_T = 2.0;

// The one-process run of seeds 1, 2 and 3 (rank 0 only; empty elsewhere), made once per tank for all tests.
const std::vector<Series>& one_process_seeds(bool walls) {
  static std::map<bool, std::vector<Series>> made;
  auto& seeds = made[walls];
  on_root([&] {
    for (int seed = static_cast<int>(seeds.size()) + 1; seed <= 3; ++seed) {
      const std::string name = std::string(walls ? "walls" : "slab") + "-seed" + std::to_string(seed);
      ASSERT_EQ(run_job(tiny_d1(walls, seed, end_T), options_for(name)).status, "succeeded");
      seeds.push_back(read_series(work_dir() / (name + ".h5")));
    }
  });
  return seeds;
}

class RunOnRanksCollapse : public testing::TestWithParam<bool> {};

// The spread of the one-process run over packing seeds: the largest difference between any two of the runs.
double seed_spread(const std::vector<Series>& runs, std::vector<double> Series::*field) {
  double spread = 0.0;
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (std::size_t j = i + 1; j < runs.size(); ++j)
      spread = std::max(spread, max_difference(runs[i].*field, runs[j].*field));
  return spread;
}

double time_mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

// The equivalence with one process, measured against the spread of three packing seeds of the one-process
// run (the largest difference between two of them: the variation a user already accepts between runs):
// - the front (the runout series): the largest difference from the one-process run
//   over the series within the seeds' largest difference;
// - the kinetic energy history: its mean over the series within the seeds' spread of that mean;
// - the balances: the potential energy's and the x momentum's means over the series, and the energy lost
//   by the end (E_k + E_p at the first row less at the last: the dissipation), each within the seeds'
//   spread of the same quantity.
// Once rounding differences have grown through the flow (here after T ~ 1: the rows agree to 6 digits
// before) a run on ranks is one more realisation of the same collapse. The kinetic energy row by row is not
// asserted: at T = 2 it is still rising and set by a few fast grains. Measured on 2-4 ranks
// (docs/parallel.md, "Agreement of a run on ranks with one process"): each difference about a tenth of the
// seeds' spread or less, but the front's (0.48 of it in the slab, 0.92 between walls) and the walled tank's
// energy lost (0.2).

TEST_P(RunOnRanksCollapse, AgreesWithOneProcessWithinTheSpreadOfThreeSeeds) {
  const bool walls = GetParam();
  const std::string tag = walls ? "walls" : "slab";
  const api::JobSpec spec = tiny_d1(walls, 1, end_T);
  const std::vector<Series>& seeds = one_process_seeds(walls);
  const auto summary = run_job_on_ranks(MPI_COMM_WORLD, spec, options_for(tag + "-ranks"));
  ASSERT_EQ(summary.has_value(), world_rank() == 0);
  if (world_rank() != 0) return;
  ASSERT_EQ(seeds.size(), 3U);
  const Series* one = &seeds[0];
  EXPECT_EQ(summary->status, "succeeded");
  EXPECT_EQ(summary->ranks.ranks, world_size());
  EXPECT_EQ(summary->ranks.px * summary->ranks.py, world_size());
  const Series ranks = read_series(work_dir() / (tag + "-ranks.h5"));
  ASSERT_EQ(ranks.T, one->T);  // the same output times
  const double front_spread = seed_spread(seeds, &Series::front);
  // The largest difference of a quantity of the run between two seeds, and between the ranks and one.
  auto spread_of = [&](auto&& quantity) {
    double spread = 0.0;
    for (const Series& x : seeds)
      for (const Series& y : seeds) spread = std::max(spread, quantity(x) - quantity(y));
    return spread;
  };
  auto difference_of = [&](auto&& quantity) { return std::abs(quantity(ranks) - quantity(*one)); };
  const auto mean_energy = [](const Series& x) { return time_mean(x.energy); };
  const double energy_spread = spread_of(mean_energy);
  const double front_diff = max_difference(ranks.front, one->front);
  const double energy_diff = difference_of(mean_energy);
  std::printf(
      "[ %s on %d ranks (%d x %d), %llu migrations, worst imbalance %.3f ] front: max |ranks - one| "
      "%.3e m, spread of 3 seeds %.3e m; mean kinetic energy: |ranks - one| %.3e J, spread of 3 seeds %.3e "
      "J\n",
      tag.c_str(), world_size(), summary->ranks.px, summary->ranks.py,
      static_cast<unsigned long long>(summary->ranks.migrations), summary->ranks.worst_imbalance, front_diff,
      front_spread, energy_diff, energy_spread);
  EXPECT_GT(front_spread, 0.0);  // the seeds do differ (else the criterion would be bitwise identity)
  EXPECT_LE(front_diff, front_spread);
  EXPECT_LE(energy_diff, energy_spread);
  // The balances.
  const auto mean_potential = [](const Series& x) { return time_mean(x.potential); };
  const auto mean_momentum = [](const Series& x) { return time_mean(x.momentum_x); };
  const auto lost = [](const Series& x) { return x.lost_energy(); };
  std::printf(
      "[ %s on %d ranks ] mean potential energy: |ranks - one| %.3e J, spread %.3e J; mean x momentum: "
      "%.3e kg m/s, spread %.3e kg m/s; energy lost by T = %.1f: one %.4e J, ranks %.4e J, |ranks - one| "
      "%.3e J, spread %.3e J\n",
      tag.c_str(), world_size(), difference_of(mean_potential), spread_of(mean_potential),
      difference_of(mean_momentum), spread_of(mean_momentum), end_T, one->lost_energy(), ranks.lost_energy(),
      difference_of(lost), spread_of(lost));
  EXPECT_GT(one->lost_energy(), 0.0);  // the collapse dissipates
  EXPECT_LE(difference_of(mean_potential), spread_of(mean_potential));
  EXPECT_LE(difference_of(mean_momentum), spread_of(mean_momentum));
  EXPECT_LE(difference_of(lost), spread_of(lost));
  // Before the rounding differences have grown (T <= 0.5, ~3500 steps: the gate still lifting, the column
  // barely moving) the run on ranks is the one-process run to rounding. Measured on 2-4 ranks: the front
  // within 4e-16 m of the one-process run's (1e-13 d), the kinetic energy within 1e-10 of its largest value
  // there, the potential energy within 8e-15 and the x momentum within 5e-11 of theirs. Asserted: the front
  // within 1e-6 d and the others within 1e-8 (100 times the largest measured, for other builds). Catches a
  // systematic error (a ghost force lost or doubled, a history dropped at a migration) that the seed spread
  // would hide.
  double early_front_diff = 0.0, early_energy_diff = 0.0, early_energy_max = 0.0;
  // The potential energy's and the x momentum's largest differences and largest values there.
  double early_potential_diff = 0.0, early_potential_max = 0.0, early_momentum_diff = 0.0,
         early_momentum_max = 0.0;
  for (std::size_t i = 0; i < std::min(ranks.T.size(), one->T.size()) && one->T[i] <= 0.5 + 1e-9; ++i) {
    early_front_diff = std::max(early_front_diff, std::abs(ranks.front[i] - one->front[i]));
    early_energy_diff = std::max(early_energy_diff, std::abs(ranks.energy[i] - one->energy[i]));
    early_energy_max = std::max(early_energy_max, one->energy[i]);
    early_potential_diff = std::max(early_potential_diff, std::abs(ranks.potential[i] - one->potential[i]));
    early_potential_max = std::max(early_potential_max, one->potential[i]);
    early_momentum_diff = std::max(early_momentum_diff, std::abs(ranks.momentum_x[i] - one->momentum_x[i]));
    early_momentum_max = std::max(early_momentum_max, std::abs(one->momentum_x[i]));
  }
  std::printf(
      "[ %s on %d ranks ] T <= 0.5: front max |ranks - one| %.3e m, kinetic energy max |ranks - one| / "
      "max %.3e, potential energy %.3e, x momentum %.3e\n",
      tag.c_str(), world_size(), early_front_diff, early_energy_diff / early_energy_max,
      early_potential_diff / early_potential_max, early_momentum_diff / early_momentum_max);
  EXPECT_LE(early_front_diff, 1e-6 * spec.grains.diameter);
  EXPECT_LE(early_energy_diff, 1e-8 * early_energy_max);
  EXPECT_LE(early_potential_diff, 1e-8 * early_potential_max);
  EXPECT_LE(early_momentum_diff, 1e-8 * early_momentum_max);
  io::ResultReader r(work_dir() / (tag + "-ranks.h5"));
  EXPECT_EQ(r.number_attribute("ranks"), world_size());
  // Every grain in the snapshots, each once (the gathered grains of every rank).
  const std::vector<double> ids = r.dataset("snapshots/2/particles/id");
  std::vector<double> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(static_cast<std::int64_t>(sorted.size()), summary->grains);
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
}

INSTANTIATE_TEST_SUITE_P(SlabAndWalls, RunOnRanksCollapse, testing::Values(false, true),
                         [](const auto& info) { return info.param ? "SideWalls" : "PeriodicSlab"; });

// A checkpoint written by the first two ranks (the run cancelled at T >= 1: the stop checkpoint, the state
// gathered from both) resumed on every rank of the run and on one process: both finish, both keep the rows
// written before the stop bitwise, and both stay within the spread of three seeds of the uninterrupted
// one-process run.
TEST(RunOnRanks, ACheckpointOfTwoRanksResumesOnEveryRankAndOnOneProcess) {
  if (world_size() < 3) GTEST_SKIP() << "needs 3 or more ranks (written on 2, resumed on all)";
  const api::JobSpec spec = tiny_d1(false, 1, end_T);
  MPI_Comm pair;
  MPI_Comm_split(MPI_COMM_WORLD, world_rank() < 2 ? 0 : MPI_UNDEFINED, world_rank(), &pair);
  const auto checkpoints = work_dir() / "checkpoints";
  std::atomic<bool> cancel{false};
  std::optional<RunSummary> first;
  // The pair runs while the other ranks wait (on_root's sleeping barrier, entered by the pair afterwards).
  if (pair != MPI_COMM_NULL) {
    RunOptions o = options_for("first");
    o.checkpoint_dir = checkpoints;
    o.progress_interval_s = 0.0;
    o.cancel = &cancel;
    o.on_progress = [&](const Progress& p) {
      if (p.T >= 1.0) cancel.store(true);
    };
    first = run_job_on_ranks(pair, spec, o);
    MPI_Comm_free(&pair);
  }
  on_root([] {});
  std::filesystem::path copy = work_dir() / "checkpoints-copy";
  on_root([&] {
    ASSERT_TRUE(first);
    EXPECT_EQ(first->status, "cancelled");
    EXPECT_EQ(first->ranks.ranks, 2);
    std::filesystem::copy(checkpoints, copy);  // the one-process resume below continues from the same one
  });
  RunOptions resumed = options_for("resumed");
  resumed.checkpoint_dir = checkpoints;
  resumed.resume = true;
  const auto on_all = run_job_on_ranks(MPI_COMM_WORLD, spec, resumed);
  const std::vector<Series>& seeds = one_process_seeds(false);
  on_root([&] {
    RunOptions o = options_for("resumed-one");
    o.checkpoint_dir = copy;
    o.resume = true;
    const RunSummary one_process = run_job(spec, o);
    ASSERT_TRUE(on_all);
    for (const RunSummary* s : {&*on_all, &one_process}) {
      EXPECT_EQ(s->status, "succeeded");
      EXPECT_GE(s->resumed_from_T, 1.0);
      EXPECT_LT(s->resumed_from_T, 1.2);
    }
    EXPECT_EQ(on_all->ranks.ranks, world_size());
    EXPECT_EQ(one_process.ranks.ranks, 1);
    const Series stopped = read_series(work_dir() / "first.h5");
    const Series& whole = seeds[0];
    const double spread = seed_spread(seeds, &Series::front);
    for (const char* name : {"resumed", "resumed-one"}) {
      const Series s = read_series(work_dir() / (std::string(name) + ".h5"));
      ASSERT_EQ(s.T, whole.T) << name;
      ASSERT_LE(stopped.front.size(), s.front.size());
      for (std::size_t i = 0; i < stopped.front.size(); ++i) EXPECT_EQ(s.front[i], stopped.front[i]) << name;
      EXPECT_LE(max_difference(s.front, whole.front), spread) << name;
    }
  });
}

// The dam break (its fluid's boxes on the ranks, rank 0 writing the result from the gathered whole grid)
// against one process. On one rank the boxes' pressure solver is the one-process solver; on more, hypre's
// PCG + PFMG to the same relative residual 1e-8 (test_fluid_solver_on_ranks measures the field differences:
// ~1e-8 of their scales after 60–80 steps). The series and the last snapshot's α_1 are compared at 1e-6 of
// their scales (100 times those differences, and far below the resolution error: the front on the tiny
// grid's 53 cells is within a few percent of Martin & Moyce).
api::JobSpec tiny_dam_break() {
  api::SpecRequest request{"dam_break", "tiny", nullptr, {"numerics.threads=1"}, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  return spec;
}

// The one-process dam break's result (run once, on rank 0; the path on every rank). Collective: call it on
// every rank, outside on_root.
std::filesystem::path dam_break_one_process() {
  static bool made = false;
  const std::filesystem::path path = work_dir() / "dam-one.h5";
  const RunOptions one_process = options_for("dam-one");  // collective (the work directory) on every rank
  on_root([&] {
    if (!made) {
      ASSERT_EQ(run_job(tiny_dam_break(), one_process).status, "succeeded");
    }
    made = true;
  });
  return path;
}

// The largest differences of a dam break's result from the one-process run's: the output times, the front
// over a, the residual height over the column's, the water volume and the last snapshot's α_1.
struct DamBreakDifference {
  std::size_t rows = 0;
  double t = 0.0, front = 0.0, height = 0.0, volume = 0.0, alpha = 0.0;
};
DamBreakDifference dam_break_difference(const std::filesystem::path& one_process,
                                        const std::filesystem::path& result) {
  io::ResultReader one(one_process), other(result);
  DamBreakDifference d;
  const auto diff = [&](const char* name) { return max_difference(other.series(name), one.series(name)); };
  d.rows = one.series("t").size();
  EXPECT_EQ(other.series("t").size(), d.rows);
  d.t = diff("t");
  d.front = diff("water_front_over_a");
  d.height = diff("residual_height_over_height");
  d.volume = diff("water_volume");
  const std::string snap = "snapshots/" + std::to_string(one.snapshot_count() - 1) + "/fields/alpha_water";
  d.alpha = max_difference(other.dataset(snap), one.dataset(snap));
  return d;
}

// Bounds: 1e-6 of each scale (the front over a runs to ~10, the others to 1), 100 times the differences the
// two pressure solvers leave (above); the output times (each the first step at or past its output time)
// within 1e-9 s, the same steps on both sides.
void expect_dam_break_agrees(const DamBreakDifference& d, double volume) {
  EXPECT_LE(d.t, 1e-9);
  EXPECT_LE(d.front, 1e-6 * 10.0);
  EXPECT_LE(d.height, 1e-6);
  EXPECT_LE(d.volume, 1e-6 * volume);
  EXPECT_LE(d.alpha, 1e-6);
}

TEST(RunOnRanks, TheDamBreakAgreesWithOneProcessToThePressureSolversTolerance) {
  const api::JobSpec spec = tiny_dam_break();
  const std::filesystem::path one_process = dam_break_one_process();
  const auto summary = run_job_on_ranks(MPI_COMM_WORLD, spec, options_for("dam-ranks"));
  ASSERT_EQ(summary.has_value(), world_rank() == 0);
  if (world_rank() != 0) return;
  EXPECT_EQ(summary->status, "succeeded");
  EXPECT_EQ(summary->ranks.ranks, world_size());
  EXPECT_EQ(summary->ranks.px, world_size());  // the slab has one cell across: cut along x only
  EXPECT_TRUE(summary->warnings.empty()) << summary->warnings.front();
  io::ResultReader ranks(work_dir() / "dam-ranks.h5");
  EXPECT_EQ(ranks.number_attribute("ranks"), world_size());
  const DamBreakDifference d = dam_break_difference(one_process, work_dir() / "dam-ranks.h5");
  std::printf(
      "[ dam break on %d ranks ] %zu rows: max |ranks - one| t %.3e s, front/a %.3e, H %.3e, volume "
      "%.3e m^3, last alpha_1 %.3e\n",
      world_size(), d.rows, d.t, d.front, d.height, d.volume, d.alpha);
  expect_dam_break_agrees(d, io::ResultReader(one_process).series("water_volume").front());
}

// A dam break's checkpoint written on the ranks (the run cancelled at half time: the stop checkpoint, the
// whole grid gathered on rank 0) resumes on one process, and a one-process checkpoint on the ranks; each
// keeps the rows before the stop bitwise and ends where the uninterrupted one-process run does.
TEST(RunOnRanks, ADamBreakCheckpointMovesBetweenTheRanksAndOneProcess) {
  if (world_size() < 2) GTEST_SKIP() << "needs 2 or more ranks";
  const api::JobSpec spec = tiny_dam_break();
  const std::filesystem::path one_process = dam_break_one_process();
  const api::SpecEstimate e = api::estimate(spec);
  const double half = 0.5 * e.end_time / e.time_scale;
  ASSERT_GT(half, 0.0);
  std::atomic<bool> cancel{false};
  auto stopping = [&](const std::string& name, const std::filesystem::path& checkpoints) {
    RunOptions o = options_for(name);
    o.checkpoint_dir = checkpoints;
    o.progress_interval_s = 0.0;
    o.cancel = &cancel;
    o.on_progress = [&](const Progress& p) {
      if (p.T >= half) cancel.store(true);
    };
    return o;
  };
  auto resuming = [&](const std::string& name, const std::filesystem::path& checkpoints) {
    RunOptions o = options_for(name);
    o.checkpoint_dir = checkpoints;
    o.resume = true;
    return o;
  };
  const double volume = [&] {
    double v = 0.0;
    on_root([&] { v = io::ResultReader(one_process).series("water_volume").front(); });
    return v;
  }();
  // Ranks -> one process.
  const auto ranks_dir = work_dir() / "dam-checkpoints-ranks";
  const auto stopped = run_job_on_ranks(MPI_COMM_WORLD, spec, stopping("dam-stop-ranks", ranks_dir));
  const RunOptions resume_one = resuming("dam-resumed-one", ranks_dir);
  on_root([&] {
    ASSERT_TRUE(stopped);
    EXPECT_EQ(stopped->status, "cancelled");
    const RunSummary s = run_job(spec, resume_one);
    EXPECT_EQ(s.status, "succeeded");
    EXPECT_GE(s.resumed_from_T, half);
  });
  // One process -> ranks.
  cancel.store(false);
  const auto one_dir = work_dir() / "dam-checkpoints-one";
  const RunOptions stop_one = stopping("dam-stop-one", one_dir);
  on_root([&] { EXPECT_EQ(run_job(spec, stop_one).status, "cancelled"); });
  const auto resumed = run_job_on_ranks(MPI_COMM_WORLD, spec, resuming("dam-resumed-ranks", one_dir));
  on_root([&] {
    ASSERT_TRUE(resumed);
    EXPECT_EQ(resumed->status, "succeeded");
    EXPECT_GE(resumed->resumed_from_T, half);
    for (const char* pair : {"ranks:one", "one:ranks"}) {
      const std::string p(pair), from = p.substr(0, p.find(':')), to = p.substr(p.find(':') + 1);
      const auto before =
          io::ResultReader(work_dir() / ("dam-stop-" + from + ".h5")).series("water_front_over_a");
      const auto after = work_dir() / ("dam-resumed-" + to + ".h5");
      const auto front = io::ResultReader(after).series("water_front_over_a");
      ASSERT_LE(before.size(), front.size()) << pair;
      for (std::size_t i = 0; i < before.size(); ++i) EXPECT_EQ(front[i], before[i]) << pair << " row " << i;
      const DamBreakDifference d = dam_break_difference(one_process, after);
      std::printf("[ dam break %s -> %s on %d ranks ] max |resumed - one| front/a %.3e, last alpha_1 %.3e\n",
                  from.c_str(), to.c_str(), world_size(), d.front, d.alpha);
      expect_dam_break_agrees(d, volume);
    }
  });
}

// A fresh packing on the ranks (an empty packing cache: dem::pack_column's DEM over a DistributedDem). It is
// another packing of the same column, not the one-process one grain by grain: asserted are the grain count,
// a settled column, and its interior solid fraction within 0.005 of the one-process packing's (the fill's
// seed-to-seed scale is +-0.003, docs/dem.md "Packing"). It is cached under the ranks' key: a second run on
// the ranks reuses it, and the one-process packing's key still finds nothing there. Cut by a cancel and
// continued from its checkpoint, it is another packing of the column too.
TEST(RunOnRanks, APackingOnTheRanksMatchesTheOneProcessPacking) {
  if (world_size() != 2) GTEST_SKIP() << "run on 2 ranks only (a packing takes a minute)";
  const api::JobSpec spec = tiny_d1(false, 1, 0.05);
  const RunOptions one_process = options_for("pack-one");  // the test cache's one-process packing
  double phi_one = 0.0;
  std::int64_t grains_one = 0;
  on_root([&] {
    const RunSummary s = run_job(spec, one_process);
    ASSERT_EQ(s.status, "succeeded");
    phi_one = s.phi0_achieved;
    grains_one = s.grains;
  });
  // Cut by a cancel in its restore (a checkpoint at every check, the engine state gathered on rank 0), then
  // continued on the ranks from the checkpoint; and the same packing uncut, in a cache of its own.
  RunOptions cut = options_for("pack-ranks-cut");
  cut.packing_cache_dir = work_dir() / "packing-on-ranks";
  cut.packing_checkpoint_interval_s = 0.0;
  cut.progress_interval_s = 0.0;
  std::atomic<bool> cancel{false};
  cut.cancel = &cancel;
  cut.on_progress = [&](const Progress& p) {
    if (p.packing.is_object() && p.packing.value("stage", "") == "restore") cancel = true;
  };
  RunOptions uncut = options_for("pack-ranks-uncut");
  uncut.packing_cache_dir = work_dir() / "packing-on-ranks-uncut";
  on_root([&] {
    std::filesystem::remove_all(cut.packing_cache_dir);
    std::filesystem::remove_all(uncut.packing_cache_dir);
  });
  const auto cancelled = run_job_on_ranks(MPI_COMM_WORLD, spec, cut);
  RunOptions fresh = options_for("pack-ranks");
  fresh.packing_cache_dir = cut.packing_cache_dir;
  std::vector<std::string> notices;
  fresh.on_notice = [&](const std::string& m) { notices.push_back(m); };
  const auto packed = run_job_on_ranks(MPI_COMM_WORLD, spec, fresh);
  const auto whole = run_job_on_ranks(MPI_COMM_WORLD, spec, uncut);
  RunOptions again = options_for("pack-ranks-again");
  again.packing_cache_dir = fresh.packing_cache_dir;
  const auto reused = run_job_on_ranks(MPI_COMM_WORLD, spec, again);
  if (world_rank() != 0) return;
  ASSERT_TRUE(cancelled && packed && whole && reused);
  EXPECT_EQ(cancelled->status, "cancelled");
  EXPECT_EQ(packed->status, "succeeded");
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("continues from its checkpoint"), std::string::npos) << notices[0];
  EXPECT_FALSE(packed->packing_from_cache);
  // Not bitwise the uncut packing: the ranks continue from the gathered state in the (cell, id) order of a
  // fresh decomposition, not in the slot order the uncut run had reached since its last migration, so a
  // grain's force terms are added in another order (docs/parallel.md "Determinism"). Measured here: the
  // phi0 of the two differ by 1e-16. Asserted, as for the uncut one: phi0 within 0.005 of the one process's.
  std::printf("[ cut and continued on the ranks ] %s: phi0 %.17g, uncut %.17g\n", notices[0].c_str(),
              packed->phi0_achieved, whole->phi0_achieved);
  EXPECT_NEAR(whole->phi0_achieved, phi_one, 0.005);
  EXPECT_EQ(packed->grains, grains_one);
  for (const std::string& w : packed->warnings) EXPECT_EQ(w.find("did not settle"), std::string::npos) << w;
  std::printf("[ packing on %d ranks ] phi0 %.4f (one process %.4f), packing wall %.1f s\n", world_size(),
              packed->phi0_achieved, phi_one, packed->packing_wall_s);
  EXPECT_NEAR(packed->phi0_achieved, phi_one, 0.005);
  EXPECT_TRUE(reused->packing_from_cache);
  EXPECT_EQ(reused->phi0_achieved, packed->phi0_achieved);
}

// The submerged collapse S1 (tiny) on 2 ranks: the grains on the fluid's boxes, the coupling on both
// (parallel::DistributedCoupling), rank 0 writing the result from the gathered grains and whole grid; and
// its checkpoints moving both ways between the ranks and one process.
//
// Equivalence: test_coupling_on_ranks shows the coupled step on ranks is the one-process step to the
// pressure solvers' tolerance (1e-8 relative) for a dilute cloud. In the dense collapse those differences
// grow through the contacts like any rounding difference (as for the dry collapse above), so the series are
// compared with the spread of two packing seeds of the one-process run: the largest difference of the front
// from the one-process run within the seeds' largest difference. Before the gate has cleared the column
// (T <= 0.3, the grains barely moving) the runs agree to the coupling's tolerance: the front within 1e-6 d
// (measured 4e-13 d).
api::JobSpec tiny_s1(int seed) {
  api::SpecRequest request{
      "S1",
      "tiny",
      nullptr,
      {"numerics.end_T=1.5", "numerics.seed=" + std::to_string(seed), "numerics.threads=1"},
      nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  spec.output.snapshot_interval_T = 0.5;
  return spec;
}

TEST(RunOnRanks, TheSubmergedCollapseRunsOnTheRanksAndItsCheckpointsMoveToAndFromOneProcess) {
  if (world_size() != 2) GTEST_SKIP() << "S1 tiny on 2 ranks";
  const auto stop_at = [](std::atomic<bool>& cancel) {
    return [&cancel](const Progress& p) {
      if (p.T >= 0.75) cancel.store(true);
    };
  };
  std::vector<Series> seeds;
  const auto one_dir = work_dir() / "s1-checkpoints-one";
  on_root([&] {
    for (int seed = 1; seed <= 2; ++seed) {
      const std::string name = "s1-one-seed" + std::to_string(seed);
      ASSERT_EQ(run_job(tiny_s1(seed), options_for(name)).status, "succeeded");
      seeds.push_back(read_series(work_dir() / (name + ".h5")));
    }
    // A one-process run stopped at T >= 0.75 (its stop checkpoint), to resume on the ranks below.
    std::atomic<bool> cancel{false};
    RunOptions o = options_for("s1-one-stop");
    o.checkpoint_dir = one_dir;
    o.progress_interval_s = 0.0;
    o.cancel = &cancel;
    o.on_progress = stop_at(cancel);
    EXPECT_EQ(run_job(tiny_s1(1), o).status, "cancelled");
  });
  // The ranks: uninterrupted; then stopped at T >= 0.75 and resumed on one process.
  const auto whole = run_job_on_ranks(MPI_COMM_WORLD, tiny_s1(1), options_for("s1-ranks"));
  const auto ranks_dir = work_dir() / "s1-checkpoints-ranks";
  std::atomic<bool> cancel{false};
  RunOptions stop = options_for("s1-ranks-stop");
  stop.checkpoint_dir = ranks_dir;
  stop.progress_interval_s = 0.0;
  stop.cancel = &cancel;
  stop.on_progress = stop_at(cancel);
  const auto stopped = run_job_on_ranks(MPI_COMM_WORLD, tiny_s1(1), stop);
  RunOptions from_one = options_for("s1-resumed-ranks");
  from_one.checkpoint_dir = one_dir;
  from_one.resume = true;
  const auto resumed_on_ranks = run_job_on_ranks(MPI_COMM_WORLD, tiny_s1(1), from_one);
  on_root([&] {
    ASSERT_EQ(seeds.size(), 2U);
    ASSERT_TRUE(whole && stopped && resumed_on_ranks);
    EXPECT_EQ(whole->status, "succeeded");
    EXPECT_EQ(whole->ranks.ranks, 2);
    EXPECT_EQ(stopped->status, "cancelled");
    EXPECT_EQ(resumed_on_ranks->status, "succeeded");
    EXPECT_GE(resumed_on_ranks->resumed_from_T, 0.75);
    RunOptions o = options_for("s1-resumed-one");
    o.checkpoint_dir = ranks_dir;
    o.resume = true;
    const RunSummary resumed_on_one = run_job(tiny_s1(1), o);
    EXPECT_EQ(resumed_on_one.status, "succeeded");
    EXPECT_GE(resumed_on_one.resumed_from_T, 0.75);

    const Series& one = seeds[0];
    const Series ranks = read_series(work_dir() / "s1-ranks.h5");
    ASSERT_EQ(ranks.T, one.T);
    const double spread = seed_spread(seeds, &Series::front);
    const double diff = max_difference(ranks.front, one.front);
    double early = 0.0;
    for (std::size_t i = 0; i < one.T.size() && one.T[i] <= 0.3 + 1e-9; ++i)
      early = std::max(early, std::abs(ranks.front[i] - one.front[i]));
    const double d = tiny_s1(1).grains.diameter;
    std::printf(
        "[ S1 tiny on 2 ranks ] front: max |ranks - one| %.3e m (%.3g d; T <= 0.3: %.3g d), spread of 2 "
        "seeds "
        "%.3e m; final front %.4f / %.4f m\n",
        diff, diff / d, early / d, spread, ranks.front.back(), one.front.back());
    EXPECT_GT(spread, 0.0);
    EXPECT_LE(diff, spread);
    EXPECT_LE(early, 1e-6 * d);
    // Each resumed run keeps the rows its stopped run wrote bitwise, and ends within the seeds' spread of the
    // uninterrupted one-process run.
    const std::pair<const char*, const char*> pairs[] = {{"s1-one-stop", "s1-resumed-ranks"},
                                                         {"s1-ranks-stop", "s1-resumed-one"}};
    for (const auto& [before, after] : pairs) {
      const Series a = read_series(work_dir() / (std::string(before) + ".h5"));
      const Series b = read_series(work_dir() / (std::string(after) + ".h5"));
      ASSERT_EQ(b.T, one.T) << after;
      ASSERT_LE(a.front.size(), b.front.size());
      for (std::size_t i = 0; i < a.front.size(); ++i)
        EXPECT_EQ(b.front[i], a.front[i]) << after << " row " << i;
      EXPECT_LE(max_difference(b.front, one.front), spread) << after;
    }
  });
}

// What runs on one process only (the settling grain) is refused on every rank, before any rank starts (so
// none waits for another).
// numerics.ranks_x x ranks_y: the run takes the rank grid asked for, one box along x and all the ranks across
// the walled tank's 20 mm (4 ghost widths of 5 mm, so up to 4 boxes fit), against the grid the run chooses
// (all boxes along x). A dry collapse is bitwise the same on any boxes (docs/parallel.md "Determinism"), so
// the series must be the same bits; the boxes asked for must be the summary's and the result's.
TEST(RunOnRanks, TheRankGridAskedForIsTheRunsAndGivesTheSameBits) {
  if (world_size() < 2) GTEST_SKIP() << "one rank has one box";
  const int n = world_size();
  auto spec_with = [n](bool ask) {
    std::vector<std::string> sets = {"numerics.end_T=1", "numerics.threads=1", "tank.sides=walls",
                                     "numerics.ranks=" + std::to_string(n)};
    if (ask) sets.insert(sets.end(), {"numerics.ranks_x=1", "numerics.ranks_y=" + std::to_string(n)});
    api::SpecRequest request{"D1", "tiny", nullptr, sets, nullptr};
    api::JobSpec spec;
    const api::SpecReport report = api::build_spec(request, spec);
    EXPECT_TRUE(report.ok());
    spec.output.snapshot_interval_T = 1.0;
    return spec;
  };
  const auto chosen = run_job_on_ranks(MPI_COMM_WORLD, spec_with(false), options_for("grid-chosen"));
  const auto asked = run_job_on_ranks(MPI_COMM_WORLD, spec_with(true), options_for("grid-asked"));
  if (world_rank() != 0) return;
  ASSERT_TRUE(chosen && asked);
  ASSERT_EQ(chosen->status, "succeeded");
  ASSERT_EQ(asked->status, "succeeded");
  EXPECT_EQ(chosen->ranks.px, n);  // the least cut area across the 20 mm column: cuts along x
  EXPECT_EQ(asked->ranks.px, 1);
  EXPECT_EQ(asked->ranks.py, n);
  EXPECT_GT(asked->ranks.migrations, 0U);
  io::ResultReader r(work_dir() / "grid-asked.h5");
  EXPECT_EQ(r.string_attribute("rank_grid"), "1 x " + std::to_string(n));
  const Series a = read_series(work_dir() / "grid-chosen.h5"), b = read_series(work_dir() / "grid-asked.h5");
  ASSERT_FALSE(a.T.empty());
  EXPECT_EQ(a.T, b.T);
  EXPECT_EQ(a.front, b.front);
  EXPECT_EQ(a.energy, b.energy);
}

TEST(RunOnRanks, ScenariosThatRunOnOneProcessAreRefusedOnEveryRank) {
  if (world_size() < 2) GTEST_SKIP() << "one rank runs every scenario";
  for (const char* preset : {"settling"}) {
    api::SpecRequest request{preset, "tiny", nullptr, {}, nullptr};
    api::JobSpec spec;
    ASSERT_TRUE(api::build_spec(request, spec).ok());
    try {
      run_job_on_ranks(MPI_COMM_WORLD, spec, options_for(std::string("refused-") + preset));
      ADD_FAILURE() << preset << " ran on " << world_size() << " ranks";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("only the collapse and the dam break run on several ranks"),
                std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace grainflow::run
