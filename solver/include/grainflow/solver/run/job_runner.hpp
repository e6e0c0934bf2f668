#pragma once
// Running one job spec end to end: its scenario (a collapse: the column packed or loaded from the packing
// cache, released, run to the end time or until the grains are at rest; the settling grain; the dam break)
// through the one run loop of solver/run/run_loop.hpp, which measures, checkpoints and writes the HDF5
// result. This is the solver's entry point for the CLI's `grainflow run` and the daemon's workers.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/dem/packing.hpp"
#include "grainflow/solver/run/collapse_dem.hpp"
#include "grainflow/solver/run/fluid_on_ranks.hpp"

namespace grainflow::run {

struct Progress {
  std::string phase;  // "packing", then "collapse", "settling" or "dam_break", then "writing"
  // Of the phase, 0..1: the packing's estimated steps (solver/run/packing_progress.hpp), else t / end time.
  double fraction = 0.0;
  double t = 0.0;  // simulated time, s
  double T = 0.0;  // t / sqrt(h0/g)
  double wall_s = 0.0;
  double eta_s = 0.0;  // estimated wall time left in the phase (0 when unknown)
  double particle_steps_per_s = 0.0;
  // The packing phase only (else null): stage (fill, restore), grains placed, steps, settling kinetic energy
  // KE / (N m g d) against the threshold that ends the stage, and the steps left (null when unknown).
  nlohmann::json packing;
  // A run on MPI ranks only (else null): ranks, rank_grid [px, py], migrations, imbalance (max / mean work
  // of the ranks over the period ending at the last migration) and worst_imbalance so far.
  nlohmann::json ranks;
  nlohmann::json to_json() const;
};

struct RunOptions {
  std::filesystem::path output;             // result file (written as <output>.partial, then renamed)
  std::filesystem::path packing_cache_dir;  // "" = pack every time
  // Checkpoints of a packing under way (dem::PackingCheckpoint), in packing_cache_dir beside the packing it
  // becomes (none without a cache directory): one every packing_checkpoint_interval_s of wall time (< 0: the
  // default, 600 s; 0: at every check), one at the end of the fill and of the first settle and one at a
  // cancel once the packing has run that long. A run of the same packing continues from it (with a notice);
  // it is removed once the packing is stored.
  double packing_checkpoint_interval_s = -1.0;
  int threads = 0;                   // 0 = the spec's numerics.threads (0 there = all cores)
  double progress_interval_s = 1.0;  // wall time between progress reports
  std::function<void(const Progress&)> on_progress;
  const std::atomic<bool>* cancel = nullptr;  // checked between engine chunks and CFD steps (<< 1 s)

  // Checkpoints of every scenario (solver/run/checkpoint.hpp, api/result_format.md "Checkpoints"); "" =
  // none. One every checkpoint_interval_s of wall time (< 0: the default, 60 s or
  // GRAINFLOW_CHECKPOINT_INTERVAL_S; 0: after every engine chunk or CFD step) and one when the run is
  // cancelled (SIGINT/SIGTERM, the daemon's shutdown). The newest two are kept; they are removed when the
  // run succeeds.
  std::filesystem::path checkpoint_dir;
  double checkpoint_interval_s = -1.0;
  // Continue from the newest valid checkpoint in checkpoint_dir (none there: start from the beginning and
  // say so through on_notice). A checkpoint of another spec, build or thread count is refused.
  bool resume = false;
  std::function<void(const std::string&)> on_notice;  // resume decisions, skipped damaged checkpoints

  // The DEM of a collapse (collapse_dem.hpp); empty: one process's engine. run_on_ranks() sets the grains on
  // MPI ranks.
  MakeCollapseDem collapse_dem;
  // The fluid of a dam break (fluid_on_ranks.hpp); empty: one process's solver. run_on_ranks() sets the
  // fluid's boxes on MPI ranks.
  MakeFluidOnRanks fluid_on_ranks;
  // The DEM of a fresh packing (dem::PackingConfig::make_dem); empty: one process's engine. run_on_ranks()
  // packs on the MPI ranks of the run, packing_ranks of them: such a packing is another packing of the same
  // column, cached apart (packing_cache.hpp).
  dem::MakePackingDem packing_dem;
  int packing_ranks = 1;
};

struct RunSummary {
  std::string status;  // succeeded, cancelled
  std::int64_t grains = 0;
  double phi0_achieved = 0.0;  // packing's interior solid fraction
  // Its spread over the interior (dem::PackingResult::phi_spread, phi_min, phi_max: boxes of about 4 d x 4
  // d).
  double phi0_spread = 0.0, phi0_min = 0.0, phi0_max = 0.0;
  // The frictions the column was filled with (column.fill_friction, fill_rolling_friction or calibrated).
  double fill_friction = 0.0, fill_rolling_friction = 0.0;
  double final_t = 0.0, final_T = 0.0;
  double final_front_x = 0.0;
  double final_runout_over_l0 = 0.0, final_runout_over_h0 = 0.0;
  double final_max_height = 0.0;
  double T_at_rest = -1.0;  // start of the kinetic-energy rest window; -1 when the run ended moving
  // The deposit fronts (collapse/front.hpp) at the end, and the deposit rest criterion
  // (collapse/rest_criterion.hpp): T_stop, the start of its window (-1 when not at rest), and its text.
  double final_front_deposit_x = 0.0;
  double final_runout_deposit_over_l0 = 0.0, final_runout_deposit_over_h0 = 0.0;
  double final_runout_x99_over_l0 = 0.0, final_runout_x999_over_l0 = 0.0;
  double T_stop = -1.0;
  std::string rest_criterion;
  double wall_time_s = 0.0, packing_wall_s = 0.0, collapse_wall_s = 0.0;
  bool packing_from_cache = false;
  double resumed_from_T = -1.0;  // T of the checkpoint this run continued from; -1 when it started fresh
  std::uint64_t checkpoints_written = 0;
  // The grains' MPI ranks and rank grid (1, 1 x 1 for one process), their migrations and the worst imbalance
  // (max / mean work of the ranks, 1 on one process) with its T.
  CollapseDem::Layout ranks;
  std::vector<std::string> warnings;
  nlohmann::json to_json() const;
};

// Pre-flight diagnostics of a spec without running it (grains, Rayleigh fraction, memory, warnings).
nlohmann::json preflight(const api::JobSpec& spec);

// Throws std::invalid_argument for a spec this build cannot run (naming what is missing) and
// std::runtime_error for failures during the run (a lost grain names its id, position, time and cause).
RunSummary run_job(const api::JobSpec& spec, const RunOptions& options);

}  // namespace grainflow::run
