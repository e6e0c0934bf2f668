// grainflow-bench-parallel-dem: the DEM on MPI ranks (parallel::DistributedDem) on the reference case, for
// comparing R ranks × 1 thread with 1 rank × T threads. --case: `reference` (the D1 slab, 43 484 grains),
// `1M` (its packing tiled 23 times across a 92 mm slab) or `full-width` (tiled 25 times between side walls
// 0.1 m apart, bench::tile_between_walls: the full-width tank at paper resolution; with --packing FILE the
// grains of FILE instead, a packing file of the packing cache, e.g. the walled full-width D1 column's, and
// the case is printed as `full-width-packed`). Prints CSV rows (header first) on rank 0:
//   case,runner,grains,ranks,threads,grid,chunks,ghost_pairs,migration,steps,rate,migrations,ghosts_mean,
//   ghost_values_per_step,entries_mean,imbalance,compute_s,migration_s,grains_sent_per_migration,exchange_s,
//   gather_grains_s,
//   gather_state_s,measure_s,recut_s,peak_rss_mb,last_rank_rss_mb,last_rank_held
// - rate: particle-steps per second over --steps steps after 10 untimed ones (the slowest rank's wall time);
// - runner: `engine` (dem::Engine::run on one process, printed with -np 1 only: today's one-process run) or
//   `ranks` (DistributedDem);
// - chunks: the force loop's cut, `slices` (the cell grid's x slices: bitwise the same on any rank count, the
//   default of a run on ranks) or `rows` (runs of equal rows, the one-process engine's cut); --chunks both
//   prints a row of each, slices first, to measure what the slices cost;
// - ghost_pairs: `out` (the pairs of two ghosts left out of each rank's list, the default of a run on ranks)
//   or `in` (evaluated too); --ghost-pairs both prints a row of each, out first;
// - migration: `in-place` (each rank keeps what it still holds and receives only what it lacked, the default
//   of a run on ranks) or `full` (every grain sent to every rank that holds it, and each engine rebuilt from
//   what it receives); --migration both prints a row of each, in-place first;
// - ghosts_mean: ghost grains per rank at the end; ghost_values_per_step: doubles sent by all ranks per step
//   in the ghost updates (15 per ghost); entries_mean: neighbour-list entries per rank at the end (pairs
//   within contact distance plus skin); imbalance: the worst max/mean work;
// - compute_s: the slowest rank's wall time in its engine's steps (forces, integration, list builds);
// - migration_s, exchange_s: the slowest rank's wall time in the timed steps' migrations and in the per-step
//   ghost updates with their reduction and the pass over the owned grains that computes its maxima (a rank
//   waiting for a slower one counts there);
//   grains_sent_per_migration: grain records all ranks sent to other ranks per timed migration;
// - gather_grains_s, gather_state_s: the wall time of one gather of all grains (an output's) and of the whole
//   state (a checkpoint's) on rank 0 after the timed steps, the mean of 3 after one untimed (which faults the
//   buffers in, as a run's first output does once), the slowest rank's (0 on the engine row); measure_s: the
//   wall time of a series row's grain measures as a run on ranks takes them (collapse::measure_grains: the
//   surface profile, the collapse measures, the deposit fronts, the bulk speed; each rank's owned grains
//   copied out and measured, the parts reduced over the ranks), the slowest rank's, the mean of 3; recut_s:
//   the wall time of placing the cuts at the work's quantiles once, per slab as a run places them (what a
//   migration's re-cut costs: DistributedDem::balanced_cuts_now), the mean of 3, the slowest rank's;
// - peak_rss_mb: the largest peak resident memory of a rank (VmHWM, the process's peak so far: rank 0's
//   includes the packing it read, and with --chunks both the second row's includes the first run);
//   last_rank_rss_mb, last_rank_held: the last rank's peak and the grains it holds (owned and ghosts), for
//   the memory per held grain.
// Usage: mpirun -np R grainflow-bench-parallel-dem [--case reference|1M|full-width] [--threads T] [--steps N]
//        [--grid PXxPY] [--chunks slices|rows|both] [--ghost-pairs out|in|both] [--migration
//        in-place|full|both] [--packing FILE]
// The packing is the one `grainflow-bench dem` caches (GRAINFLOW_BENCH_CACHE or next to that binary, passed
// here as --cache DIR when it is not the current directory); run that once first.
#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "../dem/reference_case.hpp"
#include "grainflow/solver/collapse/grain_series.hpp"
#include "grainflow/solver/dem/packing.hpp"
#include "grainflow/solver/parallel/distributed_dem.hpp"
#include "grainflow/solver/parallel/owned_grains.hpp"
#include "grainflow/solver/parallel/rank_grain_reduction.hpp"

namespace {

using namespace grainflow;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string which = "reference";
  int threads = 1;
  std::uint64_t steps = 0;
  int px = 0, py = 0;
  std::string cache;
  std::string packing;  // --packing: the full-width case's grains from this packing file
  std::string chunks = "slices";
  std::string ghost_pairs = "out";
  std::string migration = "in-place";
};

// This process's peak resident memory so far (VmHWM), in MB; 0 where /proc is not there.
double peak_rss_mb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0.0;
  char line[256];
  double kb = 0.0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmHWM: %lf kB", &kb) == 1) break;
  std::fclose(f);
  return kb / 1024.0;
}

double slowest(MPI_Comm comm, double seconds) {
  MPI_Allreduce(MPI_IN_PLACE, &seconds, 1, MPI_DOUBLE, MPI_MAX, comm);
  return seconds;
}

void run(const Options& o) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  const bool walls = o.which == "full-width";
  const bool big = o.which == "1M" || walls;
  const std::string label = o.packing.empty() ? o.which : "full-width-packed";
  const int tiles = walls ? bench::kFullWidthCopies : big ? 23 : 1;
  const double width = tiles * bench::kReferenceWidth;
  const std::uint64_t steps = o.steps ? o.steps : (big ? 100 : 2000);
  dem::ParticleStore grains;
  std::size_t n = 0;
  if (rank == 0) {
    if (!o.packing.empty()) {
      grains = dem::load_packing(o.packing);
    } else {
      std::filesystem::path dir = o.cache;
      if (dir.empty())
        dir = std::getenv("GRAINFLOW_BENCH_CACHE") ? std::getenv("GRAINFLOW_BENCH_CACHE") : ".";
      const auto path = dir / "dem_reference_packing.bin";
      if (!std::filesystem::exists(path)) {
        std::fprintf(stderr,
                     "no %s: run `grainflow-bench dem --threads 2 --steps 10` first (it packs and caches)\n",
                     path.c_str());
        MPI_Abort(MPI_COMM_WORLD, 2);
      }
      const dem::ParticleStore slab = dem::load_packing(path.string());
      grains = walls ? bench::tile_between_walls(slab) : bench::tile_y(slab, tiles);
    }
    n = grains.size();
  }
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  dem::EngineConfig cfg = bench::reference_collapse_config(width, o.threads);
  if (walls) cfg.tank.periodic_y = false;  // side walls at y = 0 and 0.1 m
  const dem::MaterialSet mats = bench::reference_materials(0.0);
  if (rank == 0)
    std::printf(
        "case,runner,grains,ranks,threads,grid,chunks,ghost_pairs,migration,steps,rate,migrations,ghosts_"
        "mean,"
        "ghost_values_per_step,entries_mean,imbalance,compute_s,migration_s,grains_sent_per_migration,"
        "exchange_s,gather_grains_s,gather_state_s,measure_s,recut_s,peak_rss_mb,last_rank_rss_mb,"
        "last_rank_held\n");
  if (ranks == 1) {
    dem::Engine e(cfg, mats, grains);
    e.run(10);
    const auto t0 = Clock::now();
    e.run(steps);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::printf(
        "%s,engine,%zu,1,%d,1x1,rows,-,-,%llu,%.6g,%llu,0,0,%zu,1,%.3f,0,0,0,0,0,0,0,0,%.0f,%.0f,%zu\n",
        label.c_str(), n, o.threads, static_cast<unsigned long long>(steps),
        static_cast<double>(n) * static_cast<double>(steps) / s,
        static_cast<unsigned long long>(e.stats().rebuilds), e.neighbors().entries(), s, peak_rss_mb(),
        peak_rss_mb(), n);
    std::fflush(stdout);
  }
  const bool one_row = o.chunks != "both" && o.ghost_pairs != "both" && o.migration != "both";
  for (const bool slices : {true, false})
    for (const bool left_out : {true, false})
      for (const bool in_place : {true, false}) {
        if (o.chunks != "both" && slices != (o.chunks == "slices")) continue;
        if (o.ghost_pairs != "both" && left_out != (o.ghost_pairs == "out")) continue;
        if (o.migration != "both" && in_place != (o.migration == "in-place")) continue;
        parallel::DistributedDemOptions opt;
        opt.chunks_on_cell_slices = slices;
        opt.ghost_pairs_left_out = left_out;
        opt.migration_in_place = in_place;
        opt.px = o.px;
        opt.py = o.py;
        parallel::DistributedDem d(MPI_COMM_WORLD, cfg, mats, grains, opt);
        if (one_row) grains = dem::ParticleStore{};  // as a run does: the packing is not kept
        d.run(10);
        const std::uint64_t migrations0 = d.stats().migrations, sent0 = d.stats().ghost_values_sent,
                            moved0 = d.stats().migration_grains_sent;
        const double migration0 = d.stats().migration_s, exchange0 = d.stats().exchange_s,
                     compute0 = d.stats().compute_s;
        MPI_Barrier(MPI_COMM_WORLD);
        const auto t0 = Clock::now();
        d.run(steps);
        const double s = slowest(MPI_COMM_WORLD, std::chrono::duration<double>(Clock::now() - t0).count());
        double ghosts = static_cast<double>(d.ghosts());
        MPI_Allreduce(MPI_IN_PLACE, &ghosts, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        double sent = static_cast<double>(d.stats().ghost_values_sent - sent0);
        MPI_Allreduce(MPI_IN_PLACE, &sent, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        double entries =
            d.local_engine() ? static_cast<double>(d.local_engine()->neighbors().entries()) : 0.0;
        MPI_Allreduce(MPI_IN_PLACE, &entries, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        const double compute_s = slowest(MPI_COMM_WORLD, d.stats().compute_s - compute0);
        const double migration_s = slowest(MPI_COMM_WORLD, d.stats().migration_s - migration0);
        double moved = static_cast<double>(d.stats().migration_grains_sent - moved0);
        MPI_Allreduce(MPI_IN_PLACE, &moved, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        const std::uint64_t timed_migrations = d.stats().migrations - migrations0;
        const double exchange_s = slowest(MPI_COMM_WORLD, d.stats().exchange_s - exchange0);
        constexpr int gathers = 3;
        MPI_Barrier(MPI_COMM_WORLD);
        dem::ParticleStore gathered;  // refilled, as a run on ranks does for its outputs
        d.gather_grains(gathered);    // the first one faults its buffers in: a run pays that once
        MPI_Barrier(MPI_COMM_WORLD);
        auto g0 = Clock::now();
        for (int k = 0; k < gathers; ++k) d.gather_grains(gathered);
        const double gather_grains_s =
            slowest(MPI_COMM_WORLD, std::chrono::duration<double>(Clock::now() - g0).count()) / gathers;
        MPI_Barrier(MPI_COMM_WORLD);
        (void)d.gather_state();
        MPI_Barrier(MPI_COMM_WORLD);
        g0 = Clock::now();
        for (int k = 0; k < gathers; ++k) (void)d.gather_state();
        const double gather_state_s =
            slowest(MPI_COMM_WORLD, std::chrono::duration<double>(Clock::now() - g0).count()) / gathers;
        // A series row's grain measures as a run on ranks takes them (run_on_ranks.cpp): each rank's owned
        // grains copied out and measured, the parts reduced over the ranks; the slowest rank's.
        collapse::ProfileSettings ps;
        ps.tank_length = cfg.tank.length;
        ps.slab_width = cfg.tank.width;
        ps.grain_diameter = bench::kReferenceDiameter;
        const parallel::RankGrainReduction reduction(MPI_COMM_WORLD);
        parallel::OwnedGrains owned;
        MPI_Barrier(MPI_COMM_WORLD);
        const auto m0 = Clock::now();
        double front = 0.0;
        for (int k = 0; k < gathers; ++k) {
          parallel::copy_owned_grains(d, owned);
          front += collapse::measure_grains(owned.state(), ps, reduction).collapse.front_x;
        }
        const double measure_s =
            slowest(MPI_COMM_WORLD, std::chrono::duration<double>(Clock::now() - m0).count()) / gathers;
        if (rank == 0 && !(front > 0.0))
          std::fprintf(stderr, "grainflow-bench-parallel-dem: no front measured\n");
        MPI_Barrier(MPI_COMM_WORLD);
        g0 = Clock::now();
        for (int k = 0; k < gathers; ++k) (void)d.balanced_cuts_now(0.0, 0.0, true);
        const double recut_s =
            slowest(MPI_COMM_WORLD, std::chrono::duration<double>(Clock::now() - g0).count()) / gathers;
        const double rss = slowest(MPI_COMM_WORLD, peak_rss_mb());
        double last[2] = {peak_rss_mb(),
                          static_cast<double>(d.local_engine() ? d.local_engine()->particles().size() : 0)};
        if (ranks > 1) {
          if (rank == ranks - 1) MPI_Send(last, 2, MPI_DOUBLE, 0, 0, MPI_COMM_WORLD);
          if (rank == 0) MPI_Recv(last, 2, MPI_DOUBLE, ranks - 1, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        }
        if (rank == 0) {
          std::printf(
              "%s,ranks,%zu,%d,%d,%dx%d,%s,%s,%s,%llu,%.6g,%llu,%.0f,%.0f,%.0f,%.3f,%.3f,%.3f,%.0f,%.3f,%.4f,"
              "%.4f,%.4f,%.4f,%.0f,%.0f,%.0f\n",
              label.c_str(), n, ranks, o.threads, d.px(), d.py(),
              opt.chunks_on_cell_slices ? "slices" : "rows", left_out ? "out" : "in",
              in_place ? "in-place" : "full", static_cast<unsigned long long>(steps),
              static_cast<double>(n) * static_cast<double>(steps) / s,
              static_cast<unsigned long long>(timed_migrations), ghosts / ranks,
              sent / static_cast<double>(steps), entries / ranks, d.stats().worst_imbalance, compute_s,
              migration_s, timed_migrations ? moved / static_cast<double>(timed_migrations) : 0.0, exchange_s,
              gather_grains_s, gather_state_s, measure_s, recut_s, rss, last[0], last[1]);
          std::fflush(stdout);
        }
      }
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  Options o;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--case")
      o.which = v;
    else if (k == "--threads")
      o.threads = std::atoi(v.c_str());
    else if (k == "--steps")
      o.steps = std::strtoull(v.c_str(), nullptr, 10);
    else if (k == "--grid")
      std::sscanf(v.c_str(), "%dx%d", &o.px, &o.py);
    else if (k == "--cache")
      o.cache = v;
    else if (k == "--chunks")
      o.chunks = v;
    else if (k == "--ghost-pairs")
      o.ghost_pairs = v;
    else if (k == "--migration")
      o.migration = v;
    else if (k == "--packing")
      o.packing = v;
  }
  int code = 0;
  if (o.which != "reference" && o.which != "1M" && o.which != "full-width") {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: --case must be reference, 1M or full-width, not %s\n",
                 o.which.c_str());
    code = 2;
  } else if (o.chunks != "slices" && o.chunks != "rows" && o.chunks != "both") {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: --chunks must be slices, rows or both, not %s\n",
                 o.chunks.c_str());
    code = 2;
  } else if (o.ghost_pairs != "out" && o.ghost_pairs != "in" && o.ghost_pairs != "both") {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: --ghost-pairs must be out, in or both, not %s\n",
                 o.ghost_pairs.c_str());
    code = 2;
  } else if (o.migration != "in-place" && o.migration != "full" && o.migration != "both") {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: --migration must be in-place, full or both, not %s\n",
                 o.migration.c_str());
    code = 2;
  } else if (!o.packing.empty() && o.which != "full-width") {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: --packing needs --case full-width\n");
    code = 2;
  } else if (!o.packing.empty() && !std::filesystem::is_regular_file(o.packing)) {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: --packing %s: no such file\n", o.packing.c_str());
    code = 2;
  } else if (o.threads < 1) {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: --threads must be >= 1\n");
    code = 2;
  }
  if (code != 0) {
    MPI_Finalize();
    return code;
  }
  try {
    run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grainflow-bench-parallel-dem: %s\n", e.what());
    code = 1;
  }
  MPI_Finalize();
  return code;
}
