#include "config.hpp"

#include <fstream>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <boost/asio/ip/address.hpp>

namespace grainflow::server {

std::optional<int> parse_config(int argc, char** argv, ServerConfig& c) {
  CLI::App app{"grainflowd: the grainflow job service (HTTP/JSON)"};
  app.set_config("--config", "", "Read options from an INI/TOML file");
  app.add_option("--bind", c.bind, "Address to listen on (non-loopback needs --token-file)")
      ->envname("GRAINFLOW_BIND")
      ->capture_default_str();
  app.add_option("--port", c.port, "TCP port (0 = any free port)")
      ->envname("GRAINFLOW_PORT")
      ->capture_default_str();
  app.add_option("--data-dir", c.data_dir, "Directory of the job index and results")
      ->envname("GRAINFLOW_DATA_DIR")
      ->capture_default_str();
  app.add_option("--workers", c.workers, "Jobs run at once")
      ->envname("GRAINFLOW_WORKERS")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--threads-per-job", c.threads_per_job, "OpenMP threads per job (0 = cores / workers)")
      ->envname("GRAINFLOW_THREADS_PER_JOB")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--token-file", c.token_file, "File with the bearer token every request but /healthz needs")
      ->envname("GRAINFLOW_TOKEN_FILE");
  app.add_option("--body-limit", c.body_limit_bytes, "Largest request body in bytes")
      ->check(CLI::Range(std::size_t{1024}, std::size_t{64} << 20))
      ->capture_default_str();
  app.add_option("--read-timeout", c.read_timeout_s, "Seconds a request may take to arrive")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--idle-timeout", c.idle_timeout_s, "Seconds an idle keep-alive connection stays open")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--io-threads", c.io_threads, "Threads serving HTTP")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--max-queued", c.max_queued, "Jobs waiting at most (429 beyond)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1000000}))
      ->capture_default_str();
  app.add_option("--packing-cache", c.packing_cache,
                 "Directory of cached packings (default <data-dir>/cache)");
  app.add_option("--max-grains", c.limits.max_grains, "Largest grain count of one job")
      ->capture_default_str();
  app.add_option("--max-cells", c.limits.max_cells, "Largest CFD grid of one job")->capture_default_str();
  app.add_option("--max-simulated-time", c.limits.max_simulated_time_s,
                 "Longest simulated time of one job, s")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (!c.token_file.empty()) {
    std::ifstream in(c.token_file);
    if (!in) {
      std::cerr << "grainflowd: --token-file: cannot read " << c.token_file << "\n";
      return 2;
    }
    std::getline(in, c.token);
    while (!c.token.empty() && (c.token.back() == '\r' || c.token.back() == ' ')) c.token.pop_back();
    if (c.token.size() < 16) {
      std::cerr << "grainflowd: --token-file: the token must be at least 16 characters\n";
      return 2;
    }
  }
  if (c.threads_per_job == 0) {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    c.threads_per_job = std::max(1, cores / c.workers);
  }
  return std::nullopt;
}

bool is_loopback(const std::string& address) {
  if (address == "localhost") return true;
  boost::system::error_code ec;
  const auto parsed = boost::asio::ip::make_address(address, ec);
  return !ec && parsed.is_loopback();
}

std::string check_config(const ServerConfig& c) {
  boost::system::error_code ec;
  if (c.bind != "localhost") {
    boost::asio::ip::make_address(c.bind, ec);
    if (ec) return "--bind: \"" + c.bind + "\" is not an IP address";
  }
  if (!is_loopback(c.bind) && c.token.empty())
    return "--bind: refusing to listen on " + c.bind +
           " without authentication; give --token-file, or bind to 127.0.0.1 (the default)";
  return {};
}

}  // namespace grainflow::server
