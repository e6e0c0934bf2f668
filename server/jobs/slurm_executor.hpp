#pragma once
// The Slurm executor (jobs/executor.hpp): each queued job becomes one `sbatch` job that runs
//   grainflow run --spec <job dir>/spec.json --out <job dir>/result.h5 --progress-json --threads N
//                 --checkpoint-dir <job dir>/checkpoint --resume
// on a compute node. The data directory must be on a file system the nodes share (absolute paths are
// passed). One poller thread submits claimed jobs, reads progress from each job's output file
// (<job dir>/slurm.out, one JSON object per line), asks squeue (then sacct) for the state, and collects
// the summary and the result into the store when a job ends. Cancel is `scancel` (SIGTERM: grainflow
// stops and keeps its partial result). The daemon's stop leaves Slurm jobs running; the next start
// re-attaches to them through <job dir>/slurm_job_id. Jobs are submitted with --requeue: a requeued job
// resumes from its checkpoint.
//
// Nothing from a request reaches a command line: job ids are server-made (is_valid_job_id), the spec is a
// file, every sbatch option comes from the daemon's configuration, and commands run with an argv
// (fork/execvp), never through a shell.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "config.hpp"
#include "jobs/data_layout.hpp"
#include "jobs/executor.hpp"
#include "store/job_store.hpp"

namespace grainflow::server {

class SlurmExecutor final : public Executor {
 public:
  using EventSink = std::function<void(const std::string& job_id, const nlohmann::json& event)>;

  SlurmExecutor(JobStore& store, const DataLayout& layout, SlurmSettings settings, int threads_per_job,
                EventSink events = {});
  ~SlurmExecutor() override;
  SlurmExecutor(const SlurmExecutor&) = delete;
  SlurmExecutor& operator=(const SlurmExecutor&) = delete;

  void start() override;
  void wake() override;
  bool cancel(const std::string& id) override;
  void stop() override;
  int running() const override;
  std::string name() const override { return "slurm"; }

 private:
  struct Tracked {
    std::string slurm_id;
    std::uintmax_t out_offset = 0;  // bytes of slurm.out already read
    std::string partial_line;
    nlohmann::json summary;  // the final {"summary": …} line, once seen
    bool cancel_requested = false, cancel_sent = false;
    int unknown_polls = 0;  // polls in which neither squeue nor sacct knew the job
  };

  void loop();
  void poll_once();
  void adopt_running();
  void submit(const JobRecord& job);
  void read_output(const std::string& id, Tracked& t);
  void collect(const std::string& id, Tracked& t, const std::string& slurm_state);
  void publish(const std::string& id, const nlohmann::json& event);

  JobStore& store_;
  const DataLayout& layout_;
  SlurmSettings settings_;
  int threads_per_job_;
  EventSink events_;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false, woken_ = false;
  std::map<std::string, Tracked> tracked_;  // job id -> its Slurm job (guarded by mutex_)
};

// ---- pure helpers, exposed for the unit tests ----

// The grainflow command a job runs (argv): the single place for the options it passes.
std::vector<std::string> grainflow_run_argv(const std::string& grainflow,
                                            const std::filesystem::path& job_dir,
                                            const std::filesystem::path& packing_cache, int threads);
// A POSIX sh batch script that execs `argv` (through `srun --mpi=pmix --ntasks=R --cpus-per-task=T` for a
// job on R > 1 ranks of T threads); every word of argv single-quoted.
std::string batch_script(const std::string& job_id, const std::vector<std::string>& argv, int ranks = 1,
                         int threads = 1);
// The sbatch command line (argv) for one job: --ntasks=ranks --cpus-per-task=threads (threads per rank),
// options from the settings, then the script path.
std::vector<std::string> sbatch_argv(const SlurmSettings& settings, const std::string& job_id,
                                     const std::filesystem::path& job_dir, int threads, int ranks = 1);
// "12345" or "12345;cluster" (sbatch --parsable) -> "12345"; nullopt for anything else.
std::optional<std::string> parse_sbatch_id(const std::string& output);
// Lines "ID|STATE[|…]" (squeue -o '%i|%T', sacct -P) -> id -> STATE (first word, upper case).
std::map<std::string, std::string> parse_state_lines(const std::string& output);
enum class SlurmPhase { active, completed, failed, cancelled };
// PENDING/RUNNING/… -> active; COMPLETED -> completed; CANCELLED -> cancelled; FAILED, TIMEOUT, … -> failed.
SlurmPhase classify_slurm_state(const std::string& state);
// The shell word 'text' (single quotes, embedded ' as '\'').
std::string shell_quote(const std::string& text);

struct ProcessResult {
  int exit_code = -1;  // -1: could not start or timed out
  std::string out, err;
};
// Runs argv[0] (looked up in PATH) with no shell, captures stdout and stderr, kills it after timeout_s.
ProcessResult run_process(const std::vector<std::string>& argv, double timeout_s);

}  // namespace grainflow::server
