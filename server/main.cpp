// grainflowd: the grainflow job service.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>

#include "config.hpp"
#include "http/server.hpp"
#include "jobs/data_layout.hpp"
#include "jobs/job_events.hpp"
#include "jobs/slurm_executor.hpp"
#include "jobs/worker_pool.hpp"
#include "service_api.hpp"
#include "store/job_store.hpp"

namespace {

// The connection cap, lowered where the process's descriptor limit would be reached first: 64
// descriptors stay for the index, result files, logs and the Slurm executor's pipes.
int effective_max_connections(int configured) {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return configured;
  const auto available = static_cast<long long>(limit.rlim_cur) - 64;
  if (available >= configured) return configured;
  const int lowered = static_cast<int>(std::max(1LL, available));
  std::cout << "grainflowd: --max-connections " << configured << " lowered to " << lowered
            << " (the descriptor limit is " << limit.rlim_cur << ")" << std::endl;
  return lowered;
}

// Runs the I/O loop until it is stopped. Every connection handler catches its own failures; should an
// exception still come out of one, it ends that handler only, is logged, and the loop goes on.
void run_io(boost::asio::io_context& io) {
  for (;;) {
    try {
      io.run();
      return;
    } catch (const std::exception& e) {
      std::cerr << "grainflowd: error in a connection handler (the connection is dropped): " << e.what()
                << std::endl;
    } catch (...) {
      std::cerr << "grainflowd: unknown error in a connection handler (the connection is dropped)"
                << std::endl;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace grainflow::server;
  ServerConfig config;
  if (auto code = parse_config(argc, argv, config)) return *code;
  if (const std::string problem = check_config(config); !problem.empty()) {
    std::cerr << "grainflowd: " << problem << "\n";
    return 2;
  }
  std::error_code fs_error;
  std::filesystem::create_directories(config.data_dir, fs_error);
  if (fs_error) {
    std::cerr << "grainflowd: --data-dir: cannot create " << config.data_dir << ": " << fs_error.message()
              << "\n";
    return 2;
  }

  try {
    const DataLayout layout(config.data_dir, config.packing_cache);
    JobStore store(layout.index());
    // Live events: the bus observes the store (declared before the executor, whose threads publish).
    // Event ids start at the start time in microseconds: they grow across restarts, so a client resuming
    // with an id of an earlier run gets a reset event instead of a wrong replay.
    const auto start_us = std::chrono::duration_cast<std::chrono::microseconds>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count();
    JobEvents events(JobEventLimits{config.max_streams, config.stream_queue_bytes, 0.5,
                                    config.sse_keepalive_s, config.event_replay},
                     static_cast<std::int64_t>(start_us));
    // Jobs left running: the local pool runs them again; the Slurm executor re-attaches to its Slurm jobs.
    std::unique_ptr<Executor> executor;
    if (config.executor == "slurm") {
      executor = std::make_unique<SlurmExecutor>(store, layout, config.slurm, config.threads_per_job);
    } else {
      int gave_up = 0;
      if (const int requeued = store.requeue_running(config.max_attempts, &gave_up); requeued > 0)
        std::cout << "grainflowd: " << requeued << " job(s) left running by the last process are queued again"
                  << std::endl;
      if (gave_up > 0)
        std::cout << "grainflowd: " << gave_up << " job(s) left running by the last process failed: started "
                  << config.max_attempts << " times without finishing (--max-attempts)" << std::endl;
      executor = std::make_unique<WorkerPool>(store, layout, config.workers, config.threads_per_job,
                                              WorkerPool::EventSink{}, config.min_free_mb);
    }
    Executor& pool = *executor;
    events.attach(store);
    pool.start();

    boost::asio::io_context io(config.io_threads);
    const ServiceApi service(config, JobServices{config, store, layout, &pool}, &events);
    const auto address =
        boost::asio::ip::make_address(config.bind == "localhost" ? "127.0.0.1" : config.bind);
    HttpServer server(
        io, {address, config.port}, [&service](const Request& r) { return service.dispatch(r); },
        HttpLimits{config.body_limit_bytes, config.read_timeout_s, config.idle_timeout_s, 16 * 1024,
                   effective_max_connections(config.max_connections)});
    server.start();

    // SIGINT/SIGTERM: stop accepting, let the open requests finish, then leave.
    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](const boost::system::error_code& ec, int signal) {
      if (ec) return;
      std::cout << "grainflowd: signal " << signal << ", shutting down" << std::endl;
      server.stop();
      events.close_all();  // event streams end (written while the pool stops)
      pool.stop();         // running jobs go back to the queue
      io.stop();
    });

    const auto endpoint = server.local_endpoint();
    std::cout << "grainflowd listening on http://" << endpoint.address().to_string() << ":" << endpoint.port()
              << " (data dir " << config.data_dir << ", " << config.workers << " worker(s) x "
              << config.threads_per_job << " thread(s), executor " << pool.name() << ")" << std::endl;

    std::vector<std::thread> threads;
    for (int i = 1; i < config.io_threads; ++i) threads.emplace_back([&io] { run_io(io); });
    run_io(io);
    for (auto& t : threads) t.join();
  } catch (const std::exception& e) {
    std::cerr << "grainflowd: " << e.what() << "\n";
    return 1;
  }
  std::cout << "grainflowd: stopped" << std::endl;
  std::cerr.flush();
  // Everything is closed: the index, the workers and their result files. A result file whose close
  // failed for lack of space stays half-open inside HDF5, and HDF5's exit handler crashes on it; the
  // process therefore ends here without running exit handlers.
  std::_Exit(0);
}
