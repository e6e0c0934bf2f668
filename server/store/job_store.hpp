#pragma once
// The durable index of grainflowd: jobs, their state transitions and sweeps, in SQLite (WAL journal).
// Every state change is one transaction, so a crash (kill -9) leaves the index consistent: a job is
// queued, running (resumable from its checkpoint after a restart), or finished with its summary.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

struct sqlite3;

namespace grainflow::server {

enum class JobStatus { queued, running, succeeded, failed, cancelled };
std::string to_string(JobStatus s);
std::optional<JobStatus> parse_job_status(std::string_view s);
bool is_finished(JobStatus s);

struct NewJob {
  nlohmann::json spec;  // canonical spec
  std::string spec_hash;
  std::string preset;      // scenario.preset label
  std::string resolution;  // scenario.resolution label
  double aspect_ratio = 0.0;
  bool submerged = false;
  std::string sweep_id;  // "" = not part of a sweep
};

struct JobRecord {
  std::string id;
  std::int64_t seq = 0;
  JobStatus status = JobStatus::queued;
  nlohmann::json spec;
  std::string spec_hash, preset, resolution, sweep_id;
  double aspect_ratio = 0.0;
  bool submerged = false;
  double created_at = 0.0, started_at = 0.0, finished_at = 0.0;  // Unix seconds, 0 = not yet
  nlohmann::json progress;                                       // null until the first report
  nlohmann::json summary;                                        // null until finished
  std::string error;
  std::string result_path;  // relative to the data directory, server-chosen
  bool cancel_requested = false;
  std::int64_t attempts = 0;  // times a worker claimed it (a daemon's clean stop does not count)
  nlohmann::json to_json() const;
};

struct JobFilter {
  std::optional<JobStatus> status;
  std::string preset, sweep_id;
  std::optional<double> min_aspect_ratio, max_aspect_ratio;
  std::optional<bool> submerged;
  std::optional<double> created_after, created_before;
  std::int64_t limit = 50;  // 1..500
  std::int64_t offset = 0;
};

struct JobPage {
  std::vector<JobRecord> jobs;
  std::int64_t total = 0;  // matching jobs, all pages
};

struct Transition {
  JobStatus status;
  double at;
};

struct SweepRecord {
  std::string id;  // "s" + 6-digit sequence + "-" + 8 hex digits
  double created_at = 0.0;
  nlohmann::json request;  // the sweep as submitted (preset, resolution, ratios, keep, seeds)
};

// An Idempotency-Key of a POST: the key, the route it was used on ("jobs" or "sweeps") and a hash of the
// request it came with. Kept idempotency_key_lifetime_s after the request.
struct IdempotencyKey {
  std::string key, kind, request_hash;
};
struct StoredKey {
  IdempotencyKey key;
  std::string created_id;  // the job or sweep the first request created (or was given)
  double created_at = 0.0;
};
constexpr double idempotency_key_lifetime_s = 24 * 3600.0;

class JobStore {
 public:
  explicit JobStore(const std::filesystem::path& database);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  // With a key, the key is stored in the same transaction (a retry finds the job, never a second one).
  JobRecord create(const NewJob& job, const IdempotencyKey* key = nullptr);
  std::optional<JobRecord> get(const std::string& id) const;
  // The newest succeeded job with this spec hash (result reuse).
  std::optional<JobRecord> find_succeeded(const std::string& spec_hash) const;
  // The oldest queued or running job with this spec hash that is not being cancelled.
  std::optional<JobRecord> find_active(const std::string& spec_hash) const;
  // An Idempotency-Key used in the last idempotency_key_lifetime_s.
  std::optional<StoredKey> find_key(const std::string& key) const;
  // Stores a key for an existing job (a reused or attached one); false if the key is already taken.
  bool remember_key(const IdempotencyKey& key, const std::string& created_id);
  JobPage list(const JobFilter& filter) const;
  std::vector<Transition> transitions(const std::string& id) const;
  std::int64_t count(JobStatus status) const;

  // Atomically moves the oldest queued job to running and returns it.
  std::optional<JobRecord> claim_next();
  void set_progress(const std::string& id, const nlohmann::json& progress);
  void finish(const std::string& id, JobStatus status, const nlohmann::json& summary,
              const std::string& error, const std::string& result_path);
  // A queued job is cancelled at once; a running one is flagged for its worker. False if unknown/finished.
  bool request_cancel(const std::string& id);
  // A sweep and its jobs, created in one transaction (all or none).
  SweepRecord create_sweep(const nlohmann::json& request, std::vector<NewJob> jobs,
                           std::vector<JobRecord>& created, const IdempotencyKey* key = nullptr);
  std::optional<SweepRecord> get_sweep(const std::string& id) const;

  // Observer hook (the live event bus): called with the job's committed row after every status transition,
  // progress update and cancel request, in commit order. It is called while the store's lock is held, so
  // it must be quick and must not call back into the store. set_observer() first calls it once for every
  // job that is queued or running (atomically with installing it), so the observer starts from the
  // current state. Exceptions thrown by the observer are swallowed (the change is already committed).
  using Observer = std::function<void(const JobRecord&)>;
  void set_observer(Observer observer);

  // After a restart: jobs left running go back to the queue (they resume from their checkpoint) while
  // they were claimed fewer than max_attempts times (0 = no limit); the others end failed with an error
  // that says so, counted in *gave_up. Returns the number requeued.
  int requeue_running(int max_attempts = 0, int* gave_up = nullptr);
  // One running job back to the queue (its worker was stopped by a shutdown).
  void requeue(const std::string& id);
  // True while a transaction is open on the connection (after a failure it must not be).
  bool in_transaction() const;

 private:
  void exec(const std::string& sql) const;
  // Ends the open transaction, if any; never throws (a failed COMMIT may have ended it already).
  void rollback() const noexcept;
  void insert_key(const IdempotencyKey& key, const std::string& created_id);  // inside a transaction
  JobRecord insert_job(const NewJob& job);                                    // inside a transaction
  void add_transition(const std::string& id, JobStatus status, double at);
  void notify_locked(const JobRecord& job) const;   // calls the observer, if any
  void notify_locked(const std::string& id) const;  // reads the row, then calls the observer

  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
  Observer observer_;
};

// Job ids are server-generated: "j" + 6-digit sequence + "-" + 8 hex digits. Anything else is rejected
// before it reaches a query or a path.
bool is_valid_job_id(std::string_view id);
bool is_valid_sweep_id(std::string_view id);

}  // namespace grainflow::server
