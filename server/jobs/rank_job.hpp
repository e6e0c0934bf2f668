#pragma once
// A job on several MPI ranks (numerics.ranks > 1) as the local executor runs it: a child process
//   mpirun -np R --oversubscribe [--allow-run-as-root] <grainflow run of grainflow_run_argv()>
// whose stdout carries one JSON progress object per line and the final {"summary": …} line (`grainflow run
// --progress-json`). Cancelling sends SIGUSR1 to mpirun, which passes it to every rank and, unlike SIGTERM
// (after which it ends the job itself, exit code 1), leaves the job to end: rank 0 writes its stop checkpoint
// and the partial result and the run ends cancelled (exit code 4). Nothing from a request reaches
// the command line: the argv is server-made paths and configured values, run without a shell.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace grainflow::server {

// The last max_bytes of a file, trailing blanks and newlines removed ("" when it cannot be read).
std::string end_of_file(const std::filesystem::path& file, std::size_t max_bytes);

// grainflow next to grainflowd (installed layout), or in the build tree (server/../client), else PATH.
std::string default_grainflow();

// The mpirun command line of a job on `ranks` ranks running `grainflow_argv`.
std::vector<std::string> mpirun_argv(const std::string& mpirun, int ranks,
                                     const std::vector<std::string>& grainflow_argv);

struct RankJobResult {
  int exit_code = -1;      // -1: mpirun could not start
  nlohmann::json summary;  // the run's summary line (null when none came)
  std::string error;       // the end of its stderr when it failed
};

// Runs argv (no shell) in a process group of its own, its stderr to `stderr_file`; every progress line to
// on_progress; SIGUSR1 once `stop()` turns true (asked about ten times a second) or on_progress throws (that
// exception is rethrown once the run has ended). A run still going stop_grace_s after SIGUSR1 gets SIGTERM,
// and kill_grace_s later the group gets SIGKILL. The error is set (the end of the stderr) unless the run
// ended with its summary line and exit code 0 or 4.
RankJobResult run_rank_job(const std::vector<std::string>& argv, const std::filesystem::path& stderr_file,
                           const std::function<void(const nlohmann::json&)>& on_progress,
                           const std::function<bool()>& stop, double stop_grace_s = 300.0,
                           double kill_grace_s = 30.0);

}  // namespace grainflow::server
