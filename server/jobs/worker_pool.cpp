#include "jobs/worker_pool.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <tuple>

#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/run/job_runner.hpp"
#include "jobs/disk_space.hpp"
#include "jobs/rank_job.hpp"
#include "jobs/slurm_executor.hpp"

namespace grainflow::server {
namespace {

constexpr auto log_interval = std::chrono::minutes(1);

std::string describe(std::exception_ptr error) {
  try {
    if (error) std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
  }
  return "unknown error";
}

// The spec's output.checkpoint_interval_s; GRAINFLOW_CHECKPOINT_INTERVAL_S, where set, overrides it for
// every job (operators and tests).
double checkpoint_interval_of(const api::JobSpec& spec) {
  const char* env = std::getenv("GRAINFLOW_CHECKPOINT_INTERVAL_S");
  return env && *env ? -1.0 : spec.output.checkpoint_interval_s;
}

}  // namespace

WorkerPool::WorkerPool(JobStore& store, const DataLayout& layout, int workers, int threads_per_job,
                       EventSink events, std::int64_t min_free_mb)
    : store_(store),
      layout_(layout),
      workers_(workers),
      threads_per_job_(threads_per_job),
      events_(std::move(events)),
      min_free_mb_(min_free_mb),
      grainflow_(default_grainflow()) {}

WorkerPool::~WorkerPool() {
  stop();
}

void WorkerPool::start() {
  for (int i = 0; i < workers_; ++i) threads_.emplace_back([this] { work(); });
}

void WorkerPool::wake() {
  wake_.notify_all();
}

void WorkerPool::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
    shutdown_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  // Outcomes still unrecorded stay `running` in the index: the next start requeues them within their
  // retry budget.
  if (!record_pending())
    std::cerr << "grainflowd: stopping with job outcomes the index could not record; the next start "
                 "requeues those jobs"
              << std::endl;
}

bool WorkerPool::cancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto it = cancel_flags_.find(id);
  if (it == cancel_flags_.end()) return false;
  it->second->store(true);
  return true;
}

int WorkerPool::running() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(cancel_flags_.size());
}

void WorkerPool::publish(const std::string& id, const nlohmann::json& event) const noexcept {
  try {
    if (events_) events_(id, event);
  } catch (...) {  // events are advisory: the index has the state
  }
}

bool WorkerPool::record(const Outcome& o) {
  try {
    store_.finish(o.id, o.status, o.summary, o.error, o.result_path);
    return true;
  } catch (const std::exception& e) {
    std::cerr << "grainflowd: job " << o.id << ": cannot record its end (" << to_string(o.status)
              << ") in the index, retried later: " << e.what() << std::endl;
  } catch (...) {
    std::cerr << "grainflowd: job " << o.id << ": cannot record its end in the index, retried later"
              << std::endl;
  }
  return false;
}

bool WorkerPool::record_pending() {
  std::vector<Outcome> pending;
  {
    std::lock_guard lock(mutex_);
    pending.swap(pending_);
  }
  std::vector<Outcome> left;
  for (auto& o : pending) {
    if (record(o))
      publish(
          o.id,
          {{"type", "status"}, {"status", to_string(o.status)}, {"summary", o.summary}, {"error", o.error}});
    else
      left.push_back(std::move(o));
  }
  std::lock_guard lock(mutex_);
  for (auto& o : left) pending_.push_back(std::move(o));
  return pending_.empty();
}

bool WorkerPool::space_for_new_jobs() {
  if (min_free_mb_ <= 0) return true;
  const auto free = free_bytes(layout_.root());
  if (!free) return true;  // unknown: the writes themselves will tell
  const std::string message = low_space_message(*free, min_free_mb_);
  if (message.empty()) return true;
  std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (last_space_log_ == std::chrono::steady_clock::time_point{} || now - last_space_log_ >= log_interval) {
    last_space_log_ = now;
    std::cerr << "grainflowd: queued jobs wait: " << message << std::endl;
  }
  return false;
}

void WorkerPool::work() {
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      if (stopping_) return;
    }
    std::optional<JobRecord> job;
    // Nothing new starts while an outcome waits to be recorded (the index cannot be written) or while
    // space is short.
    if (record_pending() && space_for_new_jobs()) {
      try {
        job = store_.claim_next();
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex_);
        const auto now = std::chrono::steady_clock::now();
        if (last_claim_error_log_ == std::chrono::steady_clock::time_point{} ||
            now - last_claim_error_log_ >= log_interval) {
          last_claim_error_log_ = now;
          std::cerr << "grainflowd: cannot take a job from the queue (retried): " << e.what() << std::endl;
        }
      } catch (...) {
      }
    }
    if (!job) {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, std::chrono::milliseconds(500), [this] { return stopping_; });
      continue;
    }
    try {
      run_one(*job);
    } catch (...) {  // run_one catches everything itself; a worker must never end the process
      std::cerr << "grainflowd: job " << job->id << ": " << describe(std::current_exception()) << std::endl;
    }
  }
}

// `mpirun -np R grainflow run --spec <job dir>/spec.json …` with the options run_job would have had: the
// threads of the job shared by its ranks, its checkpoints, the packing cache. The run's progress lines go to
// options.on_progress; `stop` (the job's cancel or the pool's shutdown) cancels it.
std::pair<JobStatus, nlohmann::json> WorkerPool::run_on_ranks(const JobRecord& job, const api::JobSpec& spec,
                                                              const run::RunOptions& options,
                                                              const std::function<bool()>& stop) {
  const auto dir = layout_.job_dir(job.id);
  {
    std::ofstream file(dir / "spec.json");
    file << job.spec.dump();
    if (!file.flush()) throw std::runtime_error("cannot write " + (dir / "spec.json").string());
  }
  const int ranks = static_cast<int>(spec.numerics.ranks);
  const int threads = threads_per_job_ > 0 ? std::max(1, threads_per_job_ / ranks) : 0;
  // The Slurm executor's command (its --out is this layout's result file), with this pool's checkpoint
  // directory.
  std::vector<std::string> grainflow =
      grainflow_run_argv(grainflow_, dir, options.packing_cache_dir, threads);
  const auto checkpoint_flag = std::find(grainflow.begin(), grainflow.end(), "--checkpoint-dir");
  if (checkpoint_flag != grainflow.end()) *std::next(checkpoint_flag) = options.checkpoint_dir.string();
  grainflow.insert(grainflow.end(), {"--progress-interval-s", std::to_string(options.progress_interval_s)});
  if (options.checkpoint_interval_s >= 0.0)
    grainflow.insert(grainflow.end(),
                     {"--checkpoint-interval-s", std::to_string(options.checkpoint_interval_s)});
  const RankJobResult r = run_rank_job(
      mpirun_argv("mpirun", ranks, grainflow), dir / "ranks.err",
      [&](const nlohmann::json& progress) {
        run::Progress p;
        p.phase = progress.value("phase", "");
        p.fraction = progress.value("fraction", 0.0);
        p.t = progress.value("t", 0.0);
        p.T = progress.value("T", 0.0);
        p.wall_s = progress.value("wall_s", 0.0);
        p.eta_s = progress.value("eta_s", 0.0);
        p.particle_steps_per_s = progress.value("particle_steps_per_s", 0.0);
        if (progress.contains("packing")) p.packing = progress["packing"];
        if (progress.contains("ranks")) p.ranks = progress["ranks"];
        options.on_progress(p);
      },
      stop);
  if (r.error.empty())
    return {r.summary.value("status", "") == "succeeded" ? JobStatus::succeeded : JobStatus::cancelled,
            r.summary};
  throw std::runtime_error("the run on " + std::to_string(ranks) +
                           " ranks failed: " + (r.error.empty() ? std::string("no summary") : r.error));
}

void WorkerPool::run_one(const JobRecord& job) {
  auto flag = std::make_shared<std::atomic<bool>>(false);
  {
    std::lock_guard lock(mutex_);
    cancel_flags_[job.id] = flag;
  }
  // Combine the per-job cancel flag with the pool's shutdown into the one flag the runner polls.
  std::atomic<bool> stop_now{false};
  publish(job.id, {{"type", "status"}, {"status", "running"}});

  JobStatus status = JobStatus::failed;
  nlohmann::json summary;
  std::string error;
  std::filesystem::path dir, result, checkpoints;
  try {
    dir = layout_.job_dir(job.id);
    result = layout_.result_file(job.id);
    checkpoints = layout_.checkpoint_dir(job.id);
    api::JobSpec spec;
    const auto parsed = api::apply_json(job.spec, spec);
    if (!parsed.ok())
      throw std::runtime_error("stored spec no longer parses: " + parsed.errors.front().message);
    std::filesystem::create_directories(dir);
    run::RunOptions options;
    options.output = result;
    options.packing_cache_dir = layout_.packing_cache();
    options.threads = threads_per_job_;
    options.cancel = &stop_now;
    options.progress_interval_s = 0.25;
    options.checkpoint_dir = checkpoints;  // a requeued job resumes from its checkpoint
    options.checkpoint_interval_s = checkpoint_interval_of(spec);
    options.resume = true;
    auto last_store = std::chrono::steady_clock::now() - std::chrono::seconds(10);
    options.on_progress = [&](const run::Progress& p) {
      if (flag->load() || shutdown_.load()) stop_now = true;
      const auto now = std::chrono::steady_clock::now();
      if (now - last_store >= std::chrono::seconds(1) || p.phase == "writing") {
        last_store = now;
        store_.set_progress(job.id, p.to_json());  // a failure here ends the job (caught below)
      }
      publish(job.id, {{"type", "progress"}, {"progress", p.to_json()}});
    };
    if (spec.numerics.ranks > 1) {  // through mpirun (rank_job.hpp), the same progress and outcome
      std::tie(status, summary) =
          run_on_ranks(job, spec, options, [&] { return flag->load() || shutdown_.load(); });
    } else {
      const auto outcome = run::run_job(spec, options);
      summary = outcome.to_json();
      status = outcome.status == "succeeded" ? JobStatus::succeeded : JobStatus::cancelled;
    }
  } catch (...) {
    error = describe(std::current_exception());
    status = JobStatus::failed;
  }

  {
    std::lock_guard lock(mutex_);
    cancel_flags_.erase(job.id);
  }
  std::error_code ignored;
  if (status == JobStatus::cancelled && shutdown_.load() && !flag->load()) {
    // Interrupted by the daemon's shutdown, not by a user: back to the queue for the next start.
    if (!result.empty()) std::filesystem::remove(result, ignored);
    try {
      store_.requeue(job.id);
      publish(job.id, {{"type", "status"}, {"status", "queued"}});
    } catch (...) {  // left running in the index: the next start requeues it
      std::cerr << "grainflowd: job " << job.id << ": cannot put it back in the queue ("
                << describe(std::current_exception()) << "); the next start requeues it" << std::endl;
    }
    return;
  }
  if (status == JobStatus::failed) {
    const auto free = free_bytes(layout_.root());
    // A write that found no space says so, or leaves (almost) nothing free behind it.
    const bool no_space = is_no_space_error(error) || (free && *free < (std::uint64_t{1} << 20));
    if (no_space) error = no_space_error(error, free);
  }
  // A cancelled or failed job is never resumed: its checkpoints go (the partial result stays).
  if (status != JobStatus::succeeded && !checkpoints.empty())
    std::filesystem::remove_all(checkpoints, ignored);
  const bool has_result = !result.empty() && std::filesystem::exists(result, ignored);
  std::string result_path;
  try {
    if (has_result) result_path = layout_.relative_result(job.id);
  } catch (...) {
  }
  Outcome outcome{job.id, status, summary, error, result_path};
  if (!error.empty()) std::cerr << "grainflowd: job " << job.id << " failed: " << error << std::endl;
  if (record(outcome)) {
    publish(job.id,
            {{"type", "status"}, {"status", to_string(status)}, {"summary", summary}, {"error", error}});
  } else {
    std::lock_guard lock(mutex_);
    pending_.push_back(std::move(outcome));
  }
}

}  // namespace grainflow::server
