// The SQLite job index: lifecycle, filters, pagination, dedupe, cancel, crash recovery, concurrent claims.
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "store/job_store.hpp"

namespace grainflow::server {
namespace {

class JobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("grainflow-store-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path db() const { return dir_ / "index.sqlite"; }

  static NewJob job(const std::string& preset, double a, bool submerged, const std::string& hash = "h",
                    const std::string& sweep = "") {
    return NewJob{nlohmann::json{{"column", {{"h0", a}}}}, hash, preset, "tiny", a, submerged, sweep};
  }

  std::filesystem::path dir_;
};

TEST_F(JobStoreTest, LifecycleIsRecordedWithTransitions) {
  JobStore store(db());
  const auto created = store.create(job("D1", 0.5, false));
  EXPECT_TRUE(is_valid_job_id(created.id)) << created.id;
  EXPECT_EQ(created.status, JobStatus::queued);
  const auto claimed = store.claim_next();
  ASSERT_TRUE(claimed);
  EXPECT_EQ(claimed->id, created.id);
  EXPECT_EQ(claimed->status, JobStatus::running);
  EXPECT_FALSE(store.claim_next()) << "nothing else is queued";
  store.set_progress(created.id, {{"fraction", 0.5}});
  EXPECT_EQ(store.get(created.id)->progress["fraction"], 0.5);
  store.finish(created.id, JobStatus::succeeded, {{"final_runout_over_l0", 0.9}}, "",
               created.id + "/result.h5");
  const auto done = store.get(created.id);
  EXPECT_EQ(done->status, JobStatus::succeeded);
  EXPECT_GT(done->finished_at, 0.0);
  EXPECT_EQ(done->summary["final_runout_over_l0"], 0.9);
  const auto history = store.transitions(created.id);
  ASSERT_EQ(history.size(), 3u);
  EXPECT_EQ(history[0].status, JobStatus::queued);
  EXPECT_EQ(history[1].status, JobStatus::running);
  EXPECT_EQ(history[2].status, JobStatus::succeeded);
  EXPECT_LE(history[0].at, history[2].at);
  EXPECT_FALSE(store.get("j000000-00000000"));
}

TEST_F(JobStoreTest, ClaimsOldestFirst) {
  JobStore store(db());
  const auto a = store.create(job("D1", 0.5, false));
  const auto b = store.create(job("D2", 1.46, false));
  EXPECT_EQ(store.claim_next()->id, a.id);
  EXPECT_EQ(store.claim_next()->id, b.id);
}

TEST_F(JobStoreTest, FiltersAndPagination) {
  JobStore store(db());
  store.create(job("D1", 0.5, false, "h1", "s1"));
  store.create(job("D2", 1.46, false, "h2", "s1"));
  store.create(job("S1", 0.5, true, "h3"));
  store.create(job("S2", 1.46, true, "h4"));
  store.claim_next();
  JobFilter f;
  EXPECT_EQ(store.list(f).total, 4);
  f.submerged = true;
  EXPECT_EQ(store.list(f).total, 2);
  f = {};
  f.min_aspect_ratio = 1.0;
  EXPECT_EQ(store.list(f).total, 2);
  f = {};
  f.sweep_id = "s1";
  EXPECT_EQ(store.list(f).total, 2);
  f = {};
  f.status = JobStatus::running;
  const auto running = store.list(f);
  ASSERT_EQ(running.total, 1);
  EXPECT_EQ(running.jobs[0].preset, "D1");
  f = {};
  f.preset = "S2";
  EXPECT_EQ(store.list(f).jobs.at(0).aspect_ratio, 1.46);
  f = {};
  f.limit = 3;
  const auto first = store.list(f);
  EXPECT_EQ(first.total, 4);
  EXPECT_EQ(first.jobs.size(), 3u);
  EXPECT_EQ(first.jobs[0].preset, "S2") << "newest first";
  f.offset = 3;
  EXPECT_EQ(store.list(f).jobs.size(), 1u);
  f = {};
  f.created_after = 1e12;
  EXPECT_EQ(store.list(f).total, 0);
}

TEST_F(JobStoreTest, FindsSucceededResultsByHash) {
  JobStore store(db());
  const auto a = store.create(job("D1", 0.5, false, "same"));
  EXPECT_FALSE(store.find_succeeded("same"));
  store.claim_next();
  store.finish(a.id, JobStatus::failed, nullptr, "boom", "");
  EXPECT_FALSE(store.find_succeeded("same")) << "only succeeded results are reused";
  const auto b = store.create(job("D1", 0.5, false, "same"));
  store.claim_next();
  store.finish(b.id, JobStatus::succeeded, nlohmann::json::object(), "", "");
  EXPECT_EQ(store.find_succeeded("same")->id, b.id);
}

TEST_F(JobStoreTest, CancelQueuedAtOnceAndRunningByFlag) {
  JobStore store(db());
  const auto running = store.create(job("D1", 0.5, false));
  const auto queued = store.create(job("D2", 1.46, false));
  store.claim_next();
  EXPECT_TRUE(store.request_cancel(queued.id));
  EXPECT_EQ(store.get(queued.id)->status, JobStatus::cancelled);
  EXPECT_TRUE(store.request_cancel(running.id));
  const auto r = store.get(running.id);
  EXPECT_EQ(r->status, JobStatus::running);
  EXPECT_TRUE(r->cancel_requested);
  EXPECT_FALSE(store.request_cancel(queued.id)) << "already finished";
  EXPECT_FALSE(store.request_cancel("j999999-ffffffff"));
}

TEST_F(JobStoreTest, SurvivesReopenAndRequeuesRunningJobs) {
  std::string id_running, id_queued, id_done;
  {
    JobStore store(db());
    id_running = store.create(job("D1", 0.5, false)).id;
    id_queued = store.create(job("D2", 1.46, false)).id;
    store.claim_next();
    id_done = store.create(job("S1", 0.5, true)).id;
  }  // as after a crash: nothing else was written
  JobStore reopened(db());
  EXPECT_EQ(reopened.get(id_running)->status, JobStatus::running);
  EXPECT_EQ(reopened.requeue_running(), 1);
  EXPECT_EQ(reopened.get(id_running)->status, JobStatus::queued);
  EXPECT_EQ(reopened.claim_next()->id, id_running) << "a resumed job keeps its place in the queue";
  EXPECT_EQ(reopened.count(JobStatus::queued), 2);
}

TEST_F(JobStoreTest, ConcurrentWorkersClaimEachJobOnce) {
  JobStore store(db());
  for (int i = 0; i < 40; ++i) store.create(job("D1", 0.5, false));
  std::mutex m;
  std::multiset<std::string> claimed;
  std::vector<std::thread> workers;
  for (int w = 0; w < 4; ++w)
    workers.emplace_back([&] {
      while (auto j = store.claim_next()) {
        std::lock_guard lock(m);
        claimed.insert(j->id);
      }
    });
  for (auto& t : workers) t.join();
  EXPECT_EQ(claimed.size(), 40u);
  EXPECT_EQ(std::set<std::string>(claimed.begin(), claimed.end()).size(), 40u);
}

// A write that fails for lack of space (here: the file size limit, as a full disk) makes SQLite end the
// transaction itself; the store's rollback must then neither throw nor replace the error, and the store
// keeps working once space is back. Run in a child process: the limit applies to the whole process.
TEST_F(JobStoreTest, AFailedCommitRollsBackWithoutThrowingAgain) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int code = 0;
    try {
      ::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails with EFBIG instead of killing
      JobStore store(db());
      const auto kept = store.create(job("D1", 0.5, false));
      rlimit original{};
      ::getrlimit(RLIMIT_FSIZE, &original);
      std::uintmax_t largest = 0;
      for (const auto& e : std::filesystem::directory_iterator(dir_))
        largest = std::max(largest, std::filesystem::file_size(e.path()));
      rlimit limited = original;
      limited.rlim_cur = static_cast<rlim_t>(largest);
      ::setrlimit(RLIMIT_FSIZE, &limited);
      NewJob big = job("D2", 1.0, false);
      big.spec["padding"] = std::string(1 << 20, 'x');
      std::string error;
      try {
        store.create(big);
      } catch (const std::exception& e) {
        error = e.what();
      }
      ::setrlimit(RLIMIT_FSIZE, &original);
      if (error.empty()) {
        std::fprintf(stderr, "the create past the size limit did not fail\n");
        code = 3;
      } else if (error.find("no transaction is active") != std::string::npos) {
        std::fprintf(stderr, "the rollback replaced the write error: %s\n", error.c_str());
        code = 4;
      } else if (store.in_transaction()) {
        std::fprintf(stderr, "a transaction is still open after: %s\n", error.c_str());
        code = 5;
      } else if (!store.get(kept.id) || store.count(JobStatus::queued) != 1) {
        std::fprintf(stderr, "the index lost or kept a job\n");
        code = 6;
      } else {
        store.create(job("S1", 0.5, true));
        if (store.count(JobStatus::queued) != 2) code = 7;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "unexpected: %s\n", e.what());
      code = 8;
    }
    std::fflush(stderr);
    ::_exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << "see the child's message above";
}

TEST_F(JobStoreTest, AJobLeftRunningIsRequeuedWithinItsRetryBudgetOnly) {
  std::string id;
  {
    JobStore store(db());
    id = store.create(job("D1", 0.5, false)).id;
    const auto claimed = store.claim_next();
    EXPECT_EQ(claimed->attempts, 1);
    EXPECT_EQ(claimed->to_json()["attempts"], 1);
    store.set_progress(id, {{"phase", "collapse"}, {"T", 1.5}});
  }  // the process dies with the job running
  {
    JobStore store(db());
    int gave_up = -1;
    EXPECT_EQ(store.requeue_running(2, &gave_up), 1);
    EXPECT_EQ(gave_up, 0);
    const auto requeued = store.get(id);
    EXPECT_EQ(requeued->status, JobStatus::queued);
    EXPECT_TRUE(requeued->progress.is_null())
        << "the dead process's progress is cleared: " << requeued->progress.dump();
    EXPECT_EQ(store.claim_next()->attempts, 2);
    // A clean stop (the daemon's shutdown) does not count against the budget.
    store.requeue(id);
    EXPECT_EQ(store.get(id)->attempts, 1);
    EXPECT_EQ(store.claim_next()->attempts, 2);
  }  // dies again
  JobStore store(db());
  int gave_up = -1;
  EXPECT_EQ(store.requeue_running(2, &gave_up), 0);
  EXPECT_EQ(gave_up, 1);
  const auto failed = store.get(id);
  EXPECT_EQ(failed->status, JobStatus::failed);
  EXPECT_NE(failed->error.find("started 2 times without finishing"), std::string::npos) << failed->error;
  EXPECT_GT(failed->finished_at, 0.0);
  EXPECT_EQ(store.transitions(id).back().status, JobStatus::failed);
  EXPECT_FALSE(store.claim_next()) << "not run again";
}

TEST_F(JobStoreTest, AnIndexWithoutTheAttemptsColumnIsMigrated) {
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db().c_str(), &raw), SQLITE_OK);
    // The jobs table as index files written before the retry budget have it.
    const char* old_schema =
        "CREATE TABLE jobs (id TEXT PRIMARY KEY, seq INTEGER UNIQUE NOT NULL, status TEXT NOT NULL, spec "
        "TEXT "
        "NOT NULL, spec_hash TEXT NOT NULL, preset TEXT NOT NULL, resolution TEXT NOT NULL, aspect_ratio "
        "REAL "
        "NOT NULL, submerged INTEGER NOT NULL, sweep_id TEXT NOT NULL DEFAULT '', created_at REAL NOT NULL, "
        "started_at REAL NOT NULL DEFAULT 0, finished_at REAL NOT NULL DEFAULT 0, progress TEXT, summary "
        "TEXT, error TEXT NOT NULL DEFAULT '', result_path TEXT NOT NULL DEFAULT '', cancel_requested "
        "INTEGER "
        "NOT NULL DEFAULT 0);"
        "INSERT INTO jobs(id, seq, status, spec, spec_hash, preset, resolution, aspect_ratio, submerged, "
        "created_at) VALUES ('j000001-0123abcd', 1, 'running', '{}', 'h', 'D1', 'tiny', 1.0, 0, 1.0);";
    ASSERT_EQ(sqlite3_exec(raw, old_schema, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  JobStore store(db());
  const auto old = store.get("j000001-0123abcd");
  ASSERT_TRUE(old);
  EXPECT_EQ(old->attempts, 0);
  EXPECT_EQ(store.requeue_running(3), 1);
  EXPECT_EQ(store.claim_next()->attempts, 1);
}

TEST_F(JobStoreTest, IdempotencyKeysAreStoredWithWhatTheyCreated) {
  JobStore store(db());
  const IdempotencyKey key{"k-1", "jobs", "hash-a"};
  const auto created = store.create(job("D1", 0.5, false), &key);
  const auto found = store.find_key("k-1");
  ASSERT_TRUE(found);
  EXPECT_EQ(found->created_id, created.id);
  EXPECT_EQ(found->key.request_hash, "hash-a");
  EXPECT_FALSE(store.find_key("k-2"));
  EXPECT_THROW(store.create(job("D2", 1.0, false), &key), std::runtime_error) << "a key is used once";
  EXPECT_EQ(store.count(JobStatus::queued), 1) << "the job of the refused key was rolled back";
  EXPECT_FALSE(store.remember_key(key, "j000002-00000000"));
  EXPECT_TRUE(store.remember_key({"k-2", "jobs", "hash-b"}, created.id));
  EXPECT_EQ(store.find_key("k-2")->created_id, created.id);
}

TEST_F(JobStoreTest, FindActiveReturnsTheQueuedOrRunningTwin) {
  JobStore store(db());
  EXPECT_FALSE(store.find_active("h1"));
  const auto a = store.create(job("D1", 0.5, false, "h1"));
  EXPECT_EQ(store.find_active("h1")->id, a.id);
  store.claim_next();
  EXPECT_EQ(store.find_active("h1")->id, a.id) << "running";
  store.request_cancel(a.id);
  EXPECT_FALSE(store.find_active("h1")) << "a job being cancelled is no twin";
  EXPECT_FALSE(store.find_active("h2"));
}

TEST(JobIds, OnlyServerShapedIdsAreValid) {
  EXPECT_TRUE(is_valid_job_id("j000001-0123abcd"));
  EXPECT_FALSE(is_valid_job_id("../etc/passwd"));
  EXPECT_FALSE(is_valid_job_id("j000001-0123ABCD"));
  EXPECT_FALSE(is_valid_job_id("j000001-0123abc"));
  EXPECT_FALSE(is_valid_job_id("x000001-0123abcd"));
  EXPECT_FALSE(is_valid_job_id(""));
}

}  // namespace
}  // namespace grainflow::server
