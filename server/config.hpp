#pragma once
// grainflowd configuration: flags, an optional config file (INI/TOML, --config) and GRAINFLOW_* environment
// variables, in that order of precedence.
#include <cstdint>
#include <optional>
#include <string>

#include "grainflow/api/validation.hpp"

namespace grainflow::server {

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
  std::int64_t max_queued = 1000;  // 429 beyond
  std::string packing_cache;       // "" = <data-dir>/cache/packings
  api::ValidationLimits limits;
};

// Parses the command line. Returns the exit code to stop with (help, bad flags, unreadable token), or
// std::nullopt to go on. Messages go to stderr.
std::optional<int> parse_config(int argc, char** argv, ServerConfig& config);

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& address);

// Start-up rules that are not about a single flag: a non-loopback bind without a token is refused.
std::string check_config(const ServerConfig& config);

}  // namespace grainflow::server
