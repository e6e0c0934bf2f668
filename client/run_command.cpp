#include "run_command.hpp"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>

#include "daemon_commands.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/run/job_runner.hpp"
#include "spec_commands.hpp"
#ifdef GRAINFLOW_WITH_MPI
#include "grainflow/solver/run/run_on_ranks.hpp"
#endif

namespace grainflow::cli {
namespace {

std::atomic<bool> interrupted{false};

extern "C" void on_interrupt(int) {
  interrupted.store(true);
}

struct RunOptionsCli {
  std::string preset, resolution = "paper", spec_file, out, packing_cache;
  std::vector<std::string> sets;
  int threads = 0;
  bool progress_json = false, no_cache = false;
  std::string checkpoint_dir;         // --checkpoint-dir
  double checkpoint_interval_s = -1;  // --checkpoint-interval-s (< 0: the runner's default, 60 s)
  double progress_interval_s = 1.0;   // --progress-interval-s
  bool resume = false;                // --resume
};

std::string default_cache_dir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::string(xdg) + "/grainflow/packings";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::string(home) + "/.cache/grainflow/packings";
  return ".grainflow-cache/packings";
}

void print_progress(const run::Progress& p, bool json, bool tty) {
  if (json) {
    std::cout << p.to_json().dump() << std::endl;
    return;
  }
  std::ostringstream line;
  line << std::fixed << std::setprecision(1) << p.phase << " " << std::setw(5) << 100.0 * p.fraction << "%";
  if (p.packing.is_object()) {  // the fill's settling energy against the threshold that ends it
    line << "  " << packing_text(p.packing) << "  wall " << std::setprecision(0) << p.wall_s << " s  ETA "
         << (p.eta_s > 0.0 ? std::to_string(std::lround(p.eta_s)) + " s" : "unknown");
  } else if (p.phase == "packing") {  // the phase's start: the cache is read, or the fill starts
    line << "  wall " << std::setprecision(0) << p.wall_s << " s";
  } else {
    line << "  T " << std::setprecision(2) << p.T << "  wall " << std::setprecision(0) << p.wall_s
         << " s  ETA " << p.eta_s << " s";
  }
  if (p.particle_steps_per_s > 0.0)
    line << "  " << std::setprecision(2) << std::scientific << p.particle_steps_per_s << " particle-steps/s";
  if (p.ranks.is_object()) line << "  " << ranks_text(p.ranks);
  if (tty) {
    const int width = 30;
    const int filled = static_cast<int>(p.fraction * width);
    std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << line.str()
              << "   " << std::flush;
  } else {
    std::cerr << line.str() << "\n";
  }
}

// The ranks of this run: MPI initialised when an MPI launcher started the process (mpirun, srun), finalised
// at the end; one rank otherwise.
class RunRanks {
 public:
  RunRanks() {
#ifdef GRAINFLOW_WITH_MPI
    if (!run::launched_by_mpi()) return;
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    mpi_ = true;
#endif
  }
  ~RunRanks() {
#ifdef GRAINFLOW_WITH_MPI
    if (mpi_) MPI_Finalize();
#endif
  }
  RunRanks(const RunRanks&) = delete;
  RunRanks& operator=(const RunRanks&) = delete;
  int rank() const {
    return rank_;
  }
  int size() const {
    return size_;
  }
  // run_job, or the run on MPI ranks: the summary on rank 0, nullopt on the others.
  std::optional<run::RunSummary> run(const api::JobSpec& spec, const run::RunOptions& options) const {
#ifdef GRAINFLOW_WITH_MPI
    if (mpi_) return run::run_job_on_ranks(MPI_COMM_WORLD, spec, options);
#endif
    return run::run_job(spec, options);
  }

 private:
  bool mpi_ = false;
  int rank_ = 0, size_ = 1;
};

int run_local(const RunOptionsCli& o) {
  // Before anything else (MPI's start-up included), so that a cancel that comes early still cancels.
  // mpirun passes SIGUSR1 on to every rank without ending the job itself (it ends the job on SIGTERM): the
  // daemon cancels a run on ranks with it.
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  std::signal(SIGUSR1, on_interrupt);
  const RunRanks ranks;
  const bool root = ranks.rank() == 0;
  api::JobSpec spec;
  api::SpecReport report;
  if (auto code = spec_from_command_line(o.preset, o.resolution, o.spec_file, o.sets, spec, report))
    return *code;
  if (root) print_report(report);
  if (!report.ok()) return exit_invalid_spec;
  // Under mpirun or srun the launch decides the ranks; a spec that asks for others is refused.
  if (ranks.size() > 1 && spec.numerics.ranks == 1) spec.numerics.ranks = ranks.size();
  if (spec.numerics.ranks != ranks.size()) {
    if (root)
      std::cerr << "error: numerics.ranks: " << spec.numerics.ranks << " ranks asked, this run has "
                << ranks.size() << " (start it with `mpirun -np " << spec.numerics.ranks
                << " grainflow run ...`, or set numerics.ranks=" << ranks.size() << ")\n";
    return exit_invalid_spec;
  }

  if ((o.resume || o.checkpoint_interval_s >= 0.0) && o.checkpoint_dir.empty()) {
    std::cerr << "error: --resume and --checkpoint-interval-s need --checkpoint-dir DIR\n";
    return exit_usage;
  }
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  run::RunOptions options;
  options.checkpoint_dir = o.checkpoint_dir;
  options.checkpoint_interval_s = o.checkpoint_interval_s;
  options.progress_interval_s = o.progress_interval_s;
  options.resume = o.resume;
  options.on_notice = [root](const std::string& m) {
    if (root) std::cerr << "checkpoint: " << m << "\n";
  };
  options.output = o.out;
  options.threads = o.threads;
  if (!o.no_cache)
    options.packing_cache_dir = o.packing_cache.empty() ? default_cache_dir() : o.packing_cache;
  options.cancel = &interrupted;
  options.on_progress = [&](const run::Progress& p) { print_progress(p, o.progress_json, tty); };
  run::RunSummary summary;
  try {
    auto ran = ranks.run(spec, options);
    if (!ran) return exit_ok;  // a rank other than 0: rank 0 reports
    summary = std::move(*ran);
  } catch (const std::invalid_argument& e) {
    if (root) std::cerr << "error: " << e.what() << "\n";
    return exit_invalid_spec;
  } catch (const std::exception& e) {
    if (root) std::cerr << (tty ? "\n" : "") << "error: the run failed: " << e.what() << "\n";
    return exit_failure;
  }
  if (tty && !o.progress_json) std::cerr << "\n";
  if (o.progress_json) {
    std::cout << nlohmann::json{{"summary", summary.to_json()}}.dump() << std::endl;
  } else {
    for (const auto& w : summary.warnings) std::cerr << "warning: " << w << "\n";
    if (spec.scenario.kind !=
        api::scenario_kind::collapse) {  // the dam break and the settling grain: no runout, no packing
      std::cout << std::setprecision(4) << "status            " << summary.status << "\n"
                << "final T           " << summary.final_T << " (t = " << summary.final_t << " s)\n";
      if (spec.scenario.kind == api::scenario_kind::dam_break)
        std::cout << "water front       " << summary.final_front_x << " m (x/a "
                  << summary.final_front_x / spec.dam_break.width << ")\n";
      std::cout << "wall time         " << summary.wall_time_s << " s\n"
                << "result            " << o.out << "\n";
      return summary.status == "succeeded" ? exit_ok : exit_cancelled;
    }
    std::cout << std::setprecision(4) << "status            " << summary.status << "\n"
              << "grains            " << summary.grains << " (phi0 " << summary.phi0_achieved
              << (summary.packing_from_cache ? ", cached packing" : "") << ")\n"
              << (summary.ranks.ranks > 1
                      ? "ranks             " + std::to_string(summary.ranks.ranks) + " (" +
                            std::to_string(summary.ranks.px) + " x " + std::to_string(summary.ranks.py) +
                            "), " + std::to_string(summary.ranks.migrations) +
                            " migrations, worst imbalance " + std::to_string(summary.ranks.worst_imbalance) +
                            "\n"
                      : std::string())
              << (summary.resumed_from_T >= 0.0
                      ? "resumed from T    " + std::to_string(summary.resumed_from_T) + " (checkpoint)\n"
                      : std::string())
              << "final T           " << summary.final_T << "\n"
              << "runout (L-L0)/L0  " << summary.final_runout_over_l0 << "   (L-L0)/h0 "
              << summary.final_runout_over_h0 << "\n"
              << "final height      " << summary.final_max_height << " m\n"
              << "T at rest         "
              << (summary.T_at_rest < 0 ? std::string("not at rest") : std::to_string(summary.T_at_rest))
              << "\n"
              << "wall time         " << summary.wall_time_s << " s (packing " << summary.packing_wall_s
              << " s, collapse " << summary.collapse_wall_s << " s)\n"
              << "result            " << o.out << "\n";
  }
  return summary.status == "succeeded" ? exit_ok : exit_cancelled;
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptionsCli>();
  auto* run = app.add_subcommand("run", "Run one job locally (no daemon) and write its HDF5 result");
  run->add_option("--preset", o->preset,
                  "D1, D2, S1, S2, S1-loose, S1-dense, D1-loose, settling or dam_break");
  run->add_option("--resolution", o->resolution, "paper, coarse or tiny")->capture_default_str();
  run->add_option("--set", o->sets,
                  "Override one parameter: path=value (repeatable; see `grainflow params`)");
  run->add_option("--spec", o->spec_file, "JSON spec file overlaid on the preset");
  run->add_option("--out", o->out, "Result file (HDF5)")->required();
  run->add_option("--threads", o->threads, "OpenMP threads (0 = numerics.threads, whose 0 = all cores)")
      ->check(CLI::Range(0, 1024));
  run->add_flag("--progress-json", o->progress_json,
                "One JSON progress object per line on stdout (for executors)");
  run->add_option("--progress-interval-s", o->progress_interval_s,
                  "Wall-clock seconds between progress reports")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  run->add_option("--packing-cache", o->packing_cache,
                  "Directory of cached packings (default ~/.cache/grainflow)");
  run->add_flag("--no-packing-cache", o->no_cache, "Always pack anew");
  run->add_option(
      "--checkpoint-dir", o->checkpoint_dir,
      "Write checkpoints to DIR (periodically, and on SIGINT/SIGTERM/SIGUSR1); removed on success");
  run->add_option("--checkpoint-interval-s", o->checkpoint_interval_s,
                  "Wall-clock seconds between checkpoints (default 60; 0 = after every engine chunk)")
      ->check(CLI::Range(0.0, 1e6));
  run->add_flag("--resume", o->resume,
                "Continue from the newest valid checkpoint in --checkpoint-dir (none there: start fresh)");
  run->callback([o] { throw CLI::RuntimeError(run_local(*o)); });
}

}  // namespace grainflow::cli
