#include "store/job_store.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <stdexcept>

namespace grainflow::server {
namespace {

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// A prepared statement with RAII and typed binding.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("SQLite: cannot prepare: ") + sqlite3_errmsg(db) + " in " + sql);
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Statement& bind(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Statement& bind_null(int i) {
    sqlite3_bind_null(stmt_, i);
    return *this;
  }
  // True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw std::runtime_error(std::string("SQLite: ") + sqlite3_errmsg(db_));
  }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p ? reinterpret_cast<const char*>(p) : "";
  }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }
  std::int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }
  bool is_null(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

constexpr const char* job_columns =
    "id, seq, status, spec, spec_hash, preset, resolution, aspect_ratio, submerged, sweep_id, created_at, "
    "started_at, finished_at, progress, summary, error, result_path, cancel_requested, attempts";

JobRecord read_job(const Statement& s) {
  JobRecord r;
  r.id = s.text(0);
  r.seq = s.integer(1);
  r.status = parse_job_status(s.text(2)).value_or(JobStatus::failed);
  r.spec = nlohmann::json::parse(s.text(3));
  r.spec_hash = s.text(4);
  r.preset = s.text(5);
  r.resolution = s.text(6);
  r.aspect_ratio = s.real(7);
  r.submerged = s.integer(8) != 0;
  r.sweep_id = s.text(9);
  r.created_at = s.real(10);
  r.started_at = s.real(11);
  r.finished_at = s.real(12);
  r.progress = s.is_null(13) ? nlohmann::json() : nlohmann::json::parse(s.text(13));
  r.summary = s.is_null(14) ? nlohmann::json() : nlohmann::json::parse(s.text(14));
  r.error = s.text(15);
  r.result_path = s.text(16);
  r.cancel_requested = s.integer(17) != 0;
  r.attempts = s.integer(18);
  return r;
}

std::string random_hex(int digits) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  std::uniform_int_distribution<unsigned> nibble(0, 15);
  std::string out;
  for (int i = 0; i < digits; ++i) out.push_back("0123456789abcdef"[nibble(rng)]);
  return out;
}

}  // namespace

std::string to_string(JobStatus s) {
  switch (s) {
    case JobStatus::queued:
      return "queued";
    case JobStatus::running:
      return "running";
    case JobStatus::succeeded:
      return "succeeded";
    case JobStatus::failed:
      return "failed";
    case JobStatus::cancelled:
      return "cancelled";
  }
  return "failed";
}

std::optional<JobStatus> parse_job_status(std::string_view s) {
  for (JobStatus v :
       {JobStatus::queued, JobStatus::running, JobStatus::succeeded, JobStatus::failed, JobStatus::cancelled})
    if (to_string(v) == s) return v;
  return std::nullopt;
}

bool is_finished(JobStatus s) {
  return s == JobStatus::succeeded || s == JobStatus::failed || s == JobStatus::cancelled;
}

namespace {
bool is_server_id(std::string_view id, char kind) {
  if (id.size() != 16 || id[0] != kind || id[7] != '-') return false;
  for (std::size_t i = 1; i < 7; ++i)
    if (id[i] < '0' || id[i] > '9') return false;
  for (std::size_t i = 8; i < 16; ++i)
    if (!((id[i] >= '0' && id[i] <= '9') || (id[i] >= 'a' && id[i] <= 'f'))) return false;
  return true;
}
}  // namespace

bool is_valid_job_id(std::string_view id) {
  return is_server_id(id, 'j');
}
bool is_valid_sweep_id(std::string_view id) {
  return is_server_id(id, 's');
}

nlohmann::json JobRecord::to_json() const {
  auto time_or_null = [](double t) { return t > 0.0 ? nlohmann::json(t) : nlohmann::json(); };
  return {{"id", id},
          {"status", grainflow::server::to_string(status)},
          {"spec", spec},
          {"spec_hash", spec_hash},
          {"preset", preset},
          {"resolution", resolution},
          {"aspect_ratio", aspect_ratio},
          {"submerged", submerged},
          {"sweep_id", sweep_id.empty() ? nlohmann::json() : nlohmann::json(sweep_id)},
          {"created_at", created_at},
          {"started_at", time_or_null(started_at)},
          {"finished_at", time_or_null(finished_at)},
          {"progress", progress},
          {"summary", summary},
          {"error", error.empty() ? nlohmann::json() : nlohmann::json(error)},
          {"cancel_requested", cancel_requested},
          {"attempts", attempts}};
}

JobStore::JobStore(const std::filesystem::path& database) {
  if (sqlite3_open_v2(database.c_str(), &db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string message = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error("cannot open the job index " + database.string() + ": " + message);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");  // a finished job survives a power cut, not only a crash
  exec("PRAGMA foreign_keys=ON");
  exec(
      "CREATE TABLE IF NOT EXISTS jobs ("
      " id TEXT PRIMARY KEY, seq INTEGER UNIQUE NOT NULL,"
      " status TEXT NOT NULL CHECK (status IN ('queued','running','succeeded','failed','cancelled')),"
      " spec TEXT NOT NULL, spec_hash TEXT NOT NULL, preset TEXT NOT NULL, resolution TEXT NOT NULL,"
      " aspect_ratio REAL NOT NULL, submerged INTEGER NOT NULL, sweep_id TEXT NOT NULL DEFAULT '',"
      " created_at REAL NOT NULL, started_at REAL NOT NULL DEFAULT 0, finished_at REAL NOT NULL DEFAULT 0,"
      " progress TEXT, summary TEXT, error TEXT NOT NULL DEFAULT '', result_path TEXT NOT NULL DEFAULT '',"
      " cancel_requested INTEGER NOT NULL DEFAULT 0)");
  exec("CREATE INDEX IF NOT EXISTS jobs_status ON jobs(status, seq)");
  exec("CREATE INDEX IF NOT EXISTS jobs_hash ON jobs(spec_hash, status)");
  exec("CREATE INDEX IF NOT EXISTS jobs_sweep ON jobs(sweep_id)");
  exec(
      "CREATE TABLE IF NOT EXISTS transitions (job_id TEXT NOT NULL REFERENCES jobs(id), status TEXT NOT "
      "NULL,"
      " at REAL NOT NULL)");
  exec("CREATE INDEX IF NOT EXISTS transitions_job ON transitions(job_id)");
  exec(
      "CREATE TABLE IF NOT EXISTS sweeps (id TEXT PRIMARY KEY, created_at REAL NOT NULL, request TEXT NOT "
      "NULL)");
  // Index files written before the retry budget have no attempts column: add it (0 for every old job).
  bool has_attempts = false;
  {
    Statement columns(db_, "PRAGMA table_info(jobs)");
    while (columns.step())
      if (columns.text(1) == "attempts") has_attempts = true;
  }
  if (!has_attempts) exec("ALTER TABLE jobs ADD COLUMN attempts INTEGER NOT NULL DEFAULT 0");
  exec(
      "CREATE TABLE IF NOT EXISTS idempotency_keys (key TEXT PRIMARY KEY, kind TEXT NOT NULL,"
      " request_hash TEXT NOT NULL, created_id TEXT NOT NULL, created_at REAL NOT NULL)");
  exec("CREATE INDEX IF NOT EXISTS idempotency_age ON idempotency_keys(created_at)");
}

JobStore::~JobStore() {
  sqlite3_close(db_);
}

void JobStore::exec(const std::string& sql) const {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error ? error : "unknown error";
    sqlite3_free(error);
    throw std::runtime_error("SQLite: " + message + " in " + sql);
  }
}

void JobStore::rollback() const noexcept {
  // A failed COMMIT or statement (SQLITE_FULL, SQLITE_IOERR) may have rolled the transaction back
  // already: a second ROLLBACK would fail with "no transaction is active".
  if (sqlite3_get_autocommit(db_) != 0) return;
  sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

bool JobStore::in_transaction() const {
  std::lock_guard lock(mutex_);
  return sqlite3_get_autocommit(db_) == 0;
}

void JobStore::add_transition(const std::string& id, JobStatus status, double at) {
  Statement(db_, "INSERT INTO transitions(job_id, status, at) VALUES (?, ?, ?)")
      .bind(1, id)
      .bind(2, to_string(status))
      .bind(3, at)
      .step();
}

JobRecord JobStore::insert_job(const NewJob& job) {
  Statement next(db_, "SELECT COALESCE(MAX(seq), 0) + 1 FROM jobs");
  next.step();
  const std::int64_t seq = next.integer(0);
  char prefix[16];
  std::snprintf(prefix, sizeof prefix, "j%06lld-", static_cast<long long>(seq % 1000000));
  const std::string id = prefix + random_hex(8);
  const double at = now_seconds();
  Statement(db_,
            "INSERT INTO jobs(id, seq, status, spec, spec_hash, preset, resolution, aspect_ratio, submerged,"
            " sweep_id, created_at) VALUES (?, ?, 'queued', ?, ?, ?, ?, ?, ?, ?, ?)")
      .bind(1, id)
      .bind(2, seq)
      .bind(3, job.spec.dump())
      .bind(4, job.spec_hash)
      .bind(5, job.preset)
      .bind(6, job.resolution)
      .bind(7, job.aspect_ratio)
      .bind(8, std::int64_t{job.submerged})
      .bind(9, job.sweep_id)
      .bind(10, at)
      .step();
  add_transition(id, JobStatus::queued, at);
  Statement s(db_, std::string("SELECT ") + job_columns + " FROM jobs WHERE id = ?");
  s.bind(1, id).step();
  return read_job(s);
}

void JobStore::set_observer(Observer observer) {
  std::lock_guard lock(mutex_);
  observer_ = std::move(observer);
  if (!observer_) return;
  Statement s(db_, std::string("SELECT ") + job_columns +
                       " FROM jobs WHERE status IN ('queued', 'running') ORDER BY seq");
  while (s.step()) notify_locked(read_job(s));
}

void JobStore::notify_locked(const JobRecord& job) const {
  if (!observer_) return;
  try {
    observer_(job);
  } catch (...) {  // the change is committed; a failing observer must not undo or hide it
  }
}

void JobStore::notify_locked(const std::string& id) const {
  if (!observer_) return;
  try {  // after a COMMIT: nothing here may reach the caller's ROLLBACK
    Statement s(db_, std::string("SELECT ") + job_columns + " FROM jobs WHERE id = ?");
    s.bind(1, id);
    if (s.step()) notify_locked(read_job(s));
  } catch (...) {
  }
}

JobRecord JobStore::create(const NewJob& job, const IdempotencyKey* key) {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    JobRecord created = insert_job(job);
    if (key) insert_key(*key, created.id);
    exec("COMMIT");
    notify_locked(created);
    return created;
  } catch (...) {
    rollback();
    throw;
  }
}

SweepRecord JobStore::create_sweep(const nlohmann::json& request, std::vector<NewJob> jobs,
                                   std::vector<JobRecord>& created, const IdempotencyKey* key) {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    Statement next(db_, "SELECT COUNT(*) + 1 FROM sweeps");
    next.step();
    char prefix[16];
    std::snprintf(prefix, sizeof prefix, "s%06lld-", static_cast<long long>(next.integer(0) % 1000000));
    SweepRecord sweep{prefix + random_hex(8), now_seconds(), request};
    Statement(db_, "INSERT INTO sweeps(id, created_at, request) VALUES (?, ?, ?)")
        .bind(1, sweep.id)
        .bind(2, sweep.created_at)
        .bind(3, request.dump())
        .step();
    created.clear();
    for (auto& job : jobs) {
      job.sweep_id = sweep.id;
      created.push_back(insert_job(job));
    }
    if (key) insert_key(*key, sweep.id);
    exec("COMMIT");
    for (const auto& job : created) notify_locked(job);
    return sweep;
  } catch (...) {
    rollback();
    throw;
  }
}

std::optional<SweepRecord> JobStore::get_sweep(const std::string& id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT id, created_at, request FROM sweeps WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return SweepRecord{s.text(0), s.real(1), nlohmann::json::parse(s.text(2))};
}

std::optional<JobRecord> JobStore::get(const std::string& id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, std::string("SELECT ") + job_columns + " FROM jobs WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_job(s);
}

std::optional<JobRecord> JobStore::find_succeeded(const std::string& spec_hash) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, std::string("SELECT ") + job_columns +
                       " FROM jobs WHERE spec_hash = ? AND status = 'succeeded' ORDER BY seq DESC LIMIT 1");
  s.bind(1, spec_hash);
  if (!s.step()) return std::nullopt;
  return read_job(s);
}

std::optional<JobRecord> JobStore::find_active(const std::string& spec_hash) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, std::string("SELECT ") + job_columns +
                       " FROM jobs WHERE spec_hash = ? AND status IN ('queued', 'running')"
                       " AND cancel_requested = 0 ORDER BY seq LIMIT 1");
  s.bind(1, spec_hash);
  if (!s.step()) return std::nullopt;
  return read_job(s);
}

void JobStore::insert_key(const IdempotencyKey& key, const std::string& created_id) {
  Statement(db_, "DELETE FROM idempotency_keys WHERE created_at < ?")
      .bind(1, now_seconds() - idempotency_key_lifetime_s)
      .step();
  Statement(
      db_,
      "INSERT INTO idempotency_keys(key, kind, request_hash, created_id, created_at) VALUES (?, ?, ?, ?, "
      "?)")
      .bind(1, key.key)
      .bind(2, key.kind)
      .bind(3, key.request_hash)
      .bind(4, created_id)
      .bind(5, now_seconds())
      .step();
}

std::optional<StoredKey> JobStore::find_key(const std::string& key) const {
  std::lock_guard lock(mutex_);
  Statement s(db_,
              "SELECT kind, request_hash, created_id, created_at FROM idempotency_keys WHERE key = ? AND "
              "created_at >= ?");
  s.bind(1, key).bind(2, now_seconds() - idempotency_key_lifetime_s);
  if (!s.step()) return std::nullopt;
  return StoredKey{{key, s.text(0), s.text(1)}, s.text(2), s.real(3)};
}

bool JobStore::remember_key(const IdempotencyKey& key, const std::string& created_id) {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    Statement existing(db_, "SELECT 1 FROM idempotency_keys WHERE key = ? AND created_at >= ?");
    existing.bind(1, key.key).bind(2, now_seconds() - idempotency_key_lifetime_s);
    const bool taken = existing.step();
    if (!taken) insert_key(key, created_id);
    exec("COMMIT");
    return !taken;
  } catch (...) {
    rollback();
    throw;
  }
}

JobPage JobStore::list(const JobFilter& f) const {
  std::string where = " WHERE 1 = 1";
  if (f.status) where += " AND status = ?1";
  if (!f.preset.empty()) where += " AND preset = ?2";
  if (!f.sweep_id.empty()) where += " AND sweep_id = ?3";
  if (f.min_aspect_ratio) where += " AND aspect_ratio >= ?4";
  if (f.max_aspect_ratio) where += " AND aspect_ratio <= ?5";
  if (f.submerged) where += " AND submerged = ?6";
  if (f.created_after) where += " AND created_at >= ?7";
  if (f.created_before) where += " AND created_at <= ?8";
  auto bind_all = [&](Statement& s) {
    if (f.status) s.bind(1, to_string(*f.status));
    if (!f.preset.empty()) s.bind(2, f.preset);
    if (!f.sweep_id.empty()) s.bind(3, f.sweep_id);
    if (f.min_aspect_ratio) s.bind(4, *f.min_aspect_ratio);
    if (f.max_aspect_ratio) s.bind(5, *f.max_aspect_ratio);
    if (f.submerged) s.bind(6, std::int64_t{*f.submerged});
    if (f.created_after) s.bind(7, *f.created_after);
    if (f.created_before) s.bind(8, *f.created_before);
  };
  std::lock_guard lock(mutex_);
  JobPage page;
  Statement count(db_, "SELECT COUNT(*) FROM jobs" + where);
  bind_all(count);
  count.step();
  page.total = count.integer(0);
  Statement s(db_, std::string("SELECT ") + job_columns + " FROM jobs" + where +
                       " ORDER BY seq DESC LIMIT ?9 OFFSET ?10");
  bind_all(s);
  s.bind(9, std::clamp<std::int64_t>(f.limit, 1, 500)).bind(10, std::max<std::int64_t>(f.offset, 0));
  while (s.step()) page.jobs.push_back(read_job(s));
  return page;
}

std::vector<Transition> JobStore::transitions(const std::string& id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT status, at FROM transitions WHERE job_id = ? ORDER BY rowid");
  s.bind(1, id);
  std::vector<Transition> out;
  while (s.step()) out.push_back({parse_job_status(s.text(0)).value_or(JobStatus::failed), s.real(1)});
  return out;
}

std::int64_t JobStore::count(JobStatus status) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT COUNT(*) FROM jobs WHERE status = ?");
  s.bind(1, to_string(status)).step();
  return s.integer(0);
}

std::optional<JobRecord> JobStore::claim_next() {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    Statement pick(db_, "SELECT id FROM jobs WHERE status = 'queued' ORDER BY seq LIMIT 1");
    if (!pick.step()) {
      exec("COMMIT");
      return std::nullopt;
    }
    const std::string id = pick.text(0);
    const double at = now_seconds();
    Statement(db_, "UPDATE jobs SET status = 'running', started_at = ?, attempts = attempts + 1 WHERE id = ?")
        .bind(1, at)
        .bind(2, id)
        .step();
    add_transition(id, JobStatus::running, at);
    exec("COMMIT");
    Statement s(db_, std::string("SELECT ") + job_columns + " FROM jobs WHERE id = ?");
    s.bind(1, id).step();
    JobRecord claimed = read_job(s);
    notify_locked(claimed);
    return claimed;
  } catch (...) {
    rollback();
    throw;
  }
}

void JobStore::set_progress(const std::string& id, const nlohmann::json& progress) {
  std::lock_guard lock(mutex_);
  Statement(db_, "UPDATE jobs SET progress = ? WHERE id = ? AND status = 'running'")
      .bind(1, progress.dump())
      .bind(2, id)
      .step();
  if (sqlite3_changes(db_) > 0) notify_locked(id);
}

void JobStore::finish(const std::string& id, JobStatus status, const nlohmann::json& summary,
                      const std::string& error, const std::string& result_path) {
  if (!is_finished(status)) throw std::logic_error("finish() needs a final status");
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    const double at = now_seconds();
    Statement(
        db_,
        "UPDATE jobs SET status = ?, summary = ?, error = ?, result_path = ?, finished_at = ? WHERE id = ?")
        .bind(1, to_string(status))
        .bind(2, summary.dump())
        .bind(3, error)
        .bind(4, result_path)
        .bind(5, at)
        .bind(6, id)
        .step();
    add_transition(id, status, at);
    exec("COMMIT");
    notify_locked(id);
  } catch (...) {
    rollback();
    throw;
  }
}

bool JobStore::request_cancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    Statement s(db_, "SELECT status FROM jobs WHERE id = ?");
    s.bind(1, id);
    if (!s.step()) {
      exec("COMMIT");
      return false;
    }
    const auto status = parse_job_status(s.text(0));
    bool accepted = false;
    if (status == JobStatus::queued) {
      const double at = now_seconds();
      Statement(db_,
                "UPDATE jobs SET status = 'cancelled', cancel_requested = 1, finished_at = ? WHERE id = ?")
          .bind(1, at)
          .bind(2, id)
          .step();
      add_transition(id, JobStatus::cancelled, at);
      accepted = true;
    } else if (status == JobStatus::running) {
      Statement(db_, "UPDATE jobs SET cancel_requested = 1 WHERE id = ?").bind(1, id).step();
      accepted = true;
    }
    exec("COMMIT");
    if (accepted) notify_locked(id);
    return accepted;
  } catch (...) {
    rollback();
    throw;
  }
}

int JobStore::requeue_running(int max_attempts, int* gave_up) {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    std::vector<std::pair<std::string, std::int64_t>> jobs;
    {
      Statement s(db_, "SELECT id, attempts FROM jobs WHERE status = 'running' ORDER BY seq");
      while (s.step()) jobs.emplace_back(s.text(0), s.integer(1));
    }
    const double at = now_seconds();
    int requeued = 0, failed = 0;
    for (const auto& [id, attempts] : jobs) {
      if (max_attempts <= 0 || attempts < max_attempts) {
        Statement(db_, "UPDATE jobs SET status = 'queued', progress = NULL WHERE id = ?").bind(1, id).step();
        add_transition(id, JobStatus::queued, at);
        ++requeued;
      } else {
        const std::string error = "started " + std::to_string(attempts) +
                                  " times without finishing (the daemon stopped each time); not run again "
                                  "(--max-attempts " +
                                  std::to_string(max_attempts) + ")";
        Statement(db_, "UPDATE jobs SET status = 'failed', error = ?, finished_at = ? WHERE id = ?")
            .bind(1, error)
            .bind(2, at)
            .bind(3, id)
            .step();
        add_transition(id, JobStatus::failed, at);
        ++failed;
      }
    }
    exec("COMMIT");
    for (const auto& job : jobs) notify_locked(job.first);
    if (gave_up) *gave_up = failed;
    return requeued;
  } catch (...) {
    rollback();
    throw;
  }
}

void JobStore::requeue(const std::string& id) {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    // Stopped by the daemon, not by the job: this start does not count against its retry budget.
    Statement(db_,
              "UPDATE jobs SET status = 'queued', progress = NULL, attempts = MAX(attempts - 1, 0)"
              " WHERE id = ? AND status = 'running'")
        .bind(1, id)
        .step();
    const bool changed = sqlite3_changes(db_) > 0;
    if (changed) add_transition(id, JobStatus::queued, now_seconds());
    exec("COMMIT");
    if (changed) notify_locked(id);
  } catch (...) {
    rollback();
    throw;
  }
}

}  // namespace grainflow::server
