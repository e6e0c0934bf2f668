// Unit: the run checkpoint format and store (solver/run/checkpoint.hpp): sections round-trip, truncated /
// corrupt / foreign / other-version files are refused with a clear error, the newest two are kept, a
// damaged newest falls back to the one before, another run's checkpoint is refused, snapshot records
// round-trip.
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "checkpoint.hpp"

namespace grainflow::run {
namespace {

std::filesystem::path temp_dir(const std::string& name) {
  const auto d =
      std::filesystem::temp_directory_path() / ("grainflow-ckpt-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(d);
  return d;
}

Checkpoint sample(double t) {
  Checkpoint c;
  c.identity = checkpoint_identity("abc123", 2);
  c.t = t;
  c.T = 10.0 * t;
  RunState s;
  s.next_series = 0.5;
  s.snapshot_index = 0;
  s.series_names = {"t", "T"};
  s.series_rows = {0.0, 0.0, 0.1, 1.0};
  s.profile_bins_written = true;
  s.profile_x = {1.0, 2.0, 3.0};
  s.profile_T = {0.0, 1.0};
  s.profile_h = {1, 2, 3, 4, 5, 6};
  s.warnings = {"a warning"};
  s.last.front_x = 0.123;
  c.set_section("run", encode_run_state(s));
  c.set_section("dem", std::string("\0\1\2engine", 9));
  return c;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Checkpoint, SectionsAndRunStateRoundTrip) {
  const Checkpoint c = sample(0.25);
  const Checkpoint d = decode_checkpoint(encode_checkpoint(c), "x");
  EXPECT_EQ(d.identity.spec_hash, "abc123");
  EXPECT_EQ(d.identity.threads, 2);
  EXPECT_EQ(d.identity.build, c.identity.build);
  EXPECT_EQ(d.t, 0.25);
  ASSERT_EQ(d.sections.size(), 2u);
  EXPECT_EQ(*d.section("dem"), std::string("\0\1\2engine", 9));
  EXPECT_EQ(d.section("fluid"), nullptr);
  const RunState s = decode_run_state(*d.section("run"), "x");
  EXPECT_EQ(s.series_rows, (std::vector<double>{0.0, 0.0, 0.1, 1.0}));
  EXPECT_EQ(s.profile_h.size(), 6u);
  EXPECT_EQ(s.warnings, std::vector<std::string>{"a warning"});
  EXPECT_EQ(s.last.front_x, 0.123);
  EXPECT_EQ(encode_run_state(s), *c.section("run"));
}

TEST(Checkpoint, TruncatedCorruptForeignAndOtherVersionFilesAreRefused) {
  const std::string bytes = encode_checkpoint(sample(0.1));
  for (std::size_t keep :
       {std::size_t{0}, std::size_t{4}, std::size_t{16}, bytes.size() / 2, bytes.size() - 1}) {
    const std::string m = error_of([&] { decode_checkpoint(bytes.substr(0, keep), "ckpt-1"); });
    EXPECT_TRUE(m.find("truncated") != std::string::npos || m.find("bad magic") != std::string::npos ||
                m.find("checksum") != std::string::npos)
        << keep << ": " << m;
    EXPECT_NE(m.find("ckpt-1"), std::string::npos) << m;
  }
  std::string flipped = bytes;
  flipped[bytes.size() - 20] ^= 1;
  EXPECT_NE(error_of([&] { decode_checkpoint(flipped, "c"); }).find("checksum"), std::string::npos);
  std::string v9 = bytes;
  const std::uint32_t nine = 9;
  std::memcpy(v9.data() + 8, &nine, 4);
  EXPECT_NE(error_of([&] { decode_checkpoint(v9, "c"); }).find("version 9"), std::string::npos);
  EXPECT_NE(
      error_of([&] { decode_checkpoint("GFDEMST1 something else", "c"); }).find("not a grainflow checkpoint"),
      std::string::npos);
  const std::string run = *sample(0.1).section("run");
  EXPECT_THROW(decode_run_state(run.substr(0, run.size() - 3), "r"), dem::StateFormatError);
}

TEST(Checkpoint, StoreKeepsTheNewestTwoAndFallsBackPastADamagedOne) {
  const auto dir = temp_dir("store");
  CheckpointStore store(dir);
  for (double t : {0.1, 0.2, 0.3}) store.write(sample(t));
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files.back().filename(), "ckpt-00000003.gfck");

  std::vector<std::string> notes;
  auto newest = store.load_newest(checkpoint_identity("abc123", 2), notes);
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest->t, 0.3);
  EXPECT_TRUE(notes.empty());

  // A crash mid-write cannot truncate a checkpoint (temp + rename), but a damaged disk can: skip it.
  std::filesystem::resize_file(files.back(), std::filesystem::file_size(files.back()) / 2);
  auto older = store.load_newest(checkpoint_identity("abc123", 2), notes);
  ASSERT_TRUE(older);
  EXPECT_EQ(older->t, 0.2);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("damaged"), std::string::npos) << notes[0];

  // A store opened later continues the numbering (its checkpoints are the newest).
  CheckpointStore again(dir);
  EXPECT_EQ(again.write(sample(0.4)).filename(), "ckpt-00000004.gfck");
  std::filesystem::remove_all(dir);
}

TEST(Checkpoint, AnotherRunsCheckpointIsRefusedNamingTheDifference) {
  const auto dir = temp_dir("mismatch");
  CheckpointStore store(dir);
  store.write(sample(0.1));
  std::vector<std::string> notes;
  const std::string threads = error_of([&] { store.load_newest(checkpoint_identity("abc123", 1), notes); });
  EXPECT_NE(threads.find("threads 2 (this run: 1)"), std::string::npos) << threads;
  const std::string spec = error_of([&] { store.load_newest(checkpoint_identity("other", 2), notes); });
  EXPECT_NE(spec.find("spec hash abc123 (this run: other)"), std::string::npos) << spec;
  CheckpointIdentity build = checkpoint_identity("abc123", 2);
  build.build += " -O0";
  EXPECT_THROW(store.load_newest(build, notes), CheckpointMismatch);
  EXPECT_FALSE(CheckpointStore(temp_dir("empty")).load_newest(build, notes));
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(temp_dir("empty"));
}

TEST(Checkpoint, SnapshotRecordsRoundTripAndAreRemovedWithTheCheckpoints) {
  const auto dir = temp_dir("snap");
  CheckpointStore store(dir);
  SnapshotRecord r;
  r.t = 0.5;
  r.T = 2.0;
  r.particles.add(7, {1e-3, 2e-3, 3e-3}, 4e-4, 2500.0, 0, 3);
  r.particles.set_velocity(0, {0.1, 0.2, 0.3});
  store.write_snapshot(0, r);
  store.write(sample(0.5));
  const SnapshotRecord back = store.read_snapshot(0);
  EXPECT_EQ(back.t, 0.5);
  EXPECT_EQ(back.particles.id, r.particles.id);
  EXPECT_EQ(back.particles.vz, r.particles.vz);
  EXPECT_EQ(back.particles.color, r.particles.color);
  EXPECT_NE(error_of([&] { store.read_snapshot(1); }).find("snapshot-00000001.gfsn"), std::string::npos);
  store.remove_all();
  EXPECT_FALSE(std::filesystem::exists(dir));
}

// A submerged run's snapshot keeps its grid fields (the water of that time) and its run section the water
// surface rows beside the profile heights.
TEST(Checkpoint, SubmergedSnapshotFieldsAndWaterSurfaceRowsRoundTrip) {
  const auto dir = temp_dir("snap-fields");
  CheckpointStore store(dir);
  SnapshotRecord r;
  r.t = 0.25;
  r.particles.add(3, {1e-3, 2e-3, 3e-3}, 4e-4, 2500.0, 0, 1);
  r.fields.push_back({"alpha_water", "1", {2, 1, 3}, {1, 1, 1, 0.5, 0.25, 0}});
  r.fields.push_back({"velocity", "m/s", {1, 1, 1, 3}, {0.1, 0.2, 0.3}});
  store.write_snapshot(0, r);
  const SnapshotRecord back = store.read_snapshot(0);
  ASSERT_EQ(back.fields.size(), 2u);
  EXPECT_EQ(back.fields[0].name, "alpha_water");
  EXPECT_EQ(back.fields[1].units, "m/s");
  EXPECT_EQ(back.fields[1].dims, r.fields[1].dims);
  EXPECT_EQ(back.fields[0].values, r.fields[0].values);
  store.remove_all();

  RunState s = decode_run_state(*sample(0.1).section("run"), "run");
  EXPECT_TRUE(s.profile_eta.empty());  // dry
  s.profile_eta = {0.1, 0.1, 0.1, 0.2, 0.2, 0.2};
  EXPECT_EQ(decode_run_state(encode_run_state(s), "run").profile_eta, s.profile_eta);
  s.profile_eta.pop_back();
  EXPECT_NE(error_of([&] { decode_run_state(encode_run_state(s), "run"); }).find("water surface"),
            std::string::npos);
}

// A checkpoint that takes c seconds is followed by at least 19 c of running: 5 % of the wall time at most.
TEST(Checkpoint, ExpensiveCheckpointsAreSpacedToStayWithinFivePercent) {
  EXPECT_EQ(checkpoint_wait_s(60.0, 0.5), 60.0);  // cheap: the interval asked for
  EXPECT_DOUBLE_EQ(checkpoint_wait_s(60.0, 10.0), 190.0);
  const double cost = 17.6;  // the whole state of 1M grains gathered from 2 ranks (docs/parallel.md)
  const double wait = checkpoint_wait_s(60.0, cost);
  EXPECT_NEAR(cost / (cost + wait), 0.05, 1e-12);
  EXPECT_EQ(checkpoint_wait_s(0.0, 5.0), 0.0);  // "after every chunk" stays so
}

TEST(Checkpoint, IntervalFromTheEnvironmentIsCheckedAndNamed) {
  ::unsetenv("GRAINFLOW_CHECKPOINT_INTERVAL_S");
  EXPECT_EQ(default_checkpoint_interval_s(), 60.0);
  ::setenv("GRAINFLOW_CHECKPOINT_INTERVAL_S", "0.5", 1);
  EXPECT_EQ(default_checkpoint_interval_s(), 0.5);
  ::setenv("GRAINFLOW_CHECKPOINT_INTERVAL_S", "-1", 1);
  EXPECT_NE(error_of([] { default_checkpoint_interval_s(); }).find("GRAINFLOW_CHECKPOINT_INTERVAL_S"),
            std::string::npos);
  ::setenv("GRAINFLOW_CHECKPOINT_INTERVAL_S", "soon", 1);
  EXPECT_THROW(default_checkpoint_interval_s(), std::invalid_argument);
  ::unsetenv("GRAINFLOW_CHECKPOINT_INTERVAL_S");
}

}  // namespace
}  // namespace grainflow::run
