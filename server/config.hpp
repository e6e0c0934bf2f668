#pragma once
// grainflowd configuration: flags, an optional config file (INI/TOML, --config) and GRAINFLOW_* environment
// variables, in that order of precedence.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "grainflow/api/validation.hpp"

namespace grainflow::server {

// The build's dashboard output directory (GRAINFLOW_DASHBOARD_DIR at compile time); installed layouts
// pass --dashboard-dir.
std::string default_dashboard_dir();

// Settings of the Slurm executor (--executor slurm). From flags or the config file only, never a request.
struct SlurmSettings {
  std::string partition, account;       // "" = the cluster's default
  std::string time_limit;               // sbatch --time, e.g. "02:00:00" ("" = partition default)
  std::vector<std::string> extra_args;  // further sbatch arguments, one word each (e.g. --qos=normal)
  std::string grainflow;                // the grainflow CLI as the nodes see it ("" = next to grainflowd)
  double poll_interval_s = 2.0;         // squeue/sacct and output files are read this often
  int max_submitted = 100;              // jobs in Slurm at once; the rest wait in grainflowd's queue
};

struct ServerConfig {
  std::string bind = "127.0.0.1";  // loopback by default; anything else needs a token
  std::uint16_t port = 8080;       // 0 = any free port (printed at start-up)
  std::string data_dir = "var/grainflow";
  int workers = 1;
  int threads_per_job = 0;  // 0 = cores / workers
  std::string token_file;   // file holding the bearer token ("" = no authentication)
  std::string token;        // read from token_file
  std::size_t body_limit_bytes = 1024 * 1024;
  int read_timeout_s = 30;  // a request must arrive completely within this time
  int idle_timeout_s = 60;  // keep-alive connections idle longer than this are closed
  int io_threads = 2;
  int max_connections = 1000;                           // open HTTP connections at most (see HttpLimits)
  std::int64_t max_queued = 1000;                       // 429 beyond
  std::string packing_cache;                            // "" = <data-dir>/cache/packings
  std::string dashboard_dir = default_dashboard_dir();  // the dashboard's static files (GET /)
  // A job's limits; numerics.ranks at most 1 unless --max-ranks allows more (the local executor starts such a
  // job through mpirun, the Slurm executor with --ntasks).
  api::ValidationLimits limits = [] {
    api::ValidationLimits l;
    l.max_ranks = 1;
    return l;
  }();
  // Live events and results (see server/routes/event_routes.hpp, result_routes.hpp).
  int max_streams = 64;                         // open event streams at most (503 beyond)
  int sse_keepalive_s = 15;                     // ": keepalive" comment on an idle event stream
  std::size_t stream_queue_bytes = 256 * 1024;  // an event reader further behind is disconnected
  std::size_t event_replay = 4096;              // events kept for Last-Event-ID resumption
  std::int64_t max_snapshot_grains = 200000;    // GET .../snapshots/{k} answers 413 above
  double disk_quota_gb = 0.0;      // result files under <data-dir>/jobs, GB = 1e9 B (0 = no quota)
  std::int64_t min_free_mb = 256;  // free space on the data directory's filesystem, MiB (0 = no check)
  int max_attempts = 3;            // starts of one job before a restart stops requeueing it
  std::string executor = "local";  // local (worker threads) or slurm (sbatch jobs)
  SlurmSettings slurm;
};

// The example config file: every setting with its description and default (grainflowd --print-config).
std::string example_config();

// Parses the command line. Returns the exit code to stop with (help, bad flags, unreadable token), or
// std::nullopt to go on. Messages go to stderr.
std::optional<int> parse_config(int argc, char** argv, ServerConfig& config);

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& address);

// Start-up rules that are not about a single flag: a non-loopback bind without a token is refused.
std::string check_config(const ServerConfig& config);

}  // namespace grainflow::server
