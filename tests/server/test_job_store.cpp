// The SQLite job index: lifecycle, filters, pagination, dedupe, cancel, crash recovery, concurrent claims.
#include <unistd.h>

#include <atomic>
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
