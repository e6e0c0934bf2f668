#pragma once
// The local executor (jobs/executor.hpp): workers that take queued jobs from the index and run them with the
// solver (grainflow_run), one job per worker, each with threads_per_job OpenMP threads. Progress goes to the
// index (at most once a second). Stopping the pool (SIGTERM) interrupts running jobs and puts them back in
// the queue, so a restart runs them again; a cancel request stops one job and keeps its partial result.
// No exception leaves a worker: a job whose writes fail ends failed (for lack of space with an error that
// says so); where even that cannot be recorded, the worker keeps the outcome and records it later, and
// claims nothing meanwhile. While the data directory's filesystem has less than min_free_mb MiB free, no
// queued job is started. A job of numerics.ranks > 1 runs as `mpirun -np R grainflow run …`
// (jobs/rank_job.hpp), its progress read from the run's JSON lines, cancelled by SIGTERM.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/run/job_runner.hpp"
#include "jobs/data_layout.hpp"
#include "jobs/executor.hpp"
#include "store/job_store.hpp"

namespace grainflow::server {

class WorkerPool final : public Executor {
 public:
  using EventSink = std::function<void(const std::string& job_id, const nlohmann::json& event)>;

  WorkerPool(JobStore& store, const DataLayout& layout, int workers, int threads_per_job,
             EventSink events = {}, std::int64_t min_free_mb = 0);
  ~WorkerPool() override;
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  void start() override;
  void wake() override;  // a job was queued
  // Interrupts running jobs (they return to the queue) and joins the workers.
  void stop() override;
  // Asks the worker running `id` to stop; false when no worker runs it.
  bool cancel(const std::string& id) override;
  int running() const override;
  std::string name() const override { return "local"; }

 private:
  // The outcome of a job, as finish() records it.
  struct Outcome {
    std::string id;
    JobStatus status = JobStatus::failed;
    nlohmann::json summary;
    std::string error, result_path;
  };
  void work();
  void run_one(const JobRecord& job);
  // A job of numerics.ranks > 1: its run through mpirun (jobs/rank_job.hpp); throws when it failed.
  std::pair<JobStatus, nlohmann::json> run_on_ranks(const JobRecord& job, const api::JobSpec& spec,
                                                    const run::RunOptions& options,
                                                    const std::function<bool()>& stop);
  bool record(const Outcome& outcome);  // finish(); false (logged) when the index cannot be written
  bool record_pending();                // retries the outcomes not recorded yet; true when none is left
  bool space_for_new_jobs();            // the --min-free-mb check, logged once a minute
  void publish(const std::string& id, const nlohmann::json& event) const noexcept;

  JobStore& store_;
  const DataLayout& layout_;
  int workers_, threads_per_job_;
  EventSink events_;
  std::int64_t min_free_mb_;
  std::vector<Outcome> pending_;  // outcomes finish() could not record yet (guarded by mutex_)
  std::chrono::steady_clock::time_point last_space_log_{}, last_claim_error_log_{};  // guarded by mutex_
  std::vector<std::thread> threads_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::map<std::string, std::shared_ptr<std::atomic<bool>>> cancel_flags_;
  std::atomic<bool> shutdown_{false};
  std::string grainflow_;  // the CLI that runs the jobs on ranks (default_grainflow())
};

}  // namespace grainflow::server
