#pragma once
// Run-level checkpoints (api/result_format.md "Checkpoints", docs/dem.md "Restart"): everything a stopped
// run needs to continue so that its result datasets are bitwise those of an uninterrupted run with the same
// build and thread count.
//
// A checkpoint file `ckpt-<sequence>.gfck` is a list of named sections after a header that identifies the
// run (spec hash, build, threads); resume refuses a checkpoint of another run. Sections: "run" (RunState: the
// loop's counters and the rows already written, run_loop.hpp) and those of the scenario's engines: a
// collapse "dem" (dem::EngineState), a submerged (CFD-DEM) collapse also "fluid" (fluid::FluidState) and
// "coupling" (coupling::CouplingState and the t = 0 basal pressures, SubmergedTank); the settling grain
// "dem", "fluid" and "coupling" (SubmergedTank too); the dam break "fluid". Snapshots are kept beside the
// checkpoints, one file per snapshot (`snapshot-<k>.gfsn`), so a checkpoint does not grow with them; resume
// rewrites them into the new result file.
//
// File format (version 1), machine byte order:
//   "GFCKPT01" | u32 version | u32 byte-order mark 0x01020304 | u64 sequence | string spec_hash |
//   string build | i64 threads | f64 t | f64 T | u32 section count |
//   per section: string name | u64 size | u64 FNV-1a-64 | bytes     | u64 FNV-1a-64 of everything before
// (string = u64 length + bytes). Written to a temporary name, fsync'ed, then renamed: a crash leaves the
// previous checkpoints intact. The newest two are kept.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grainflow/solver/collapse/diagnostics.hpp"
#include "grainflow/solver/dem/binary_io.hpp"
#include "grainflow/solver/dem/particles.hpp"

namespace grainflow::run {

inline constexpr std::uint32_t kCheckpointVersion = 2;  // 2: the packing's phi spread and fill friction

// A checkpoint that belongs to another run (spec, build or thread count): resuming from it could not
// reproduce the uninterrupted run, so it is refused.
class CheckpointMismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CheckpointIdentity {
  std::string spec_hash;
  std::string build;  // version, compiler, build type and flags
  std::int64_t threads = 0;
};

// The identity of a run of this build: spec hash, solver::build_info() and the effective thread count.
CheckpointIdentity checkpoint_identity(const std::string& spec_hash, std::int64_t threads);

struct Checkpoint {
  CheckpointIdentity identity;
  std::uint64_t sequence = 0;
  double t = 0.0, T = 0.0;  // simulated time of the state (for messages and the summary)
  std::vector<std::pair<std::string, std::string>> sections;  // name, bytes

  const std::string* section(std::string_view name) const;
  void set_section(const std::string& name, std::string bytes);
};

std::string encode_checkpoint(const Checkpoint& c);
// Throws dem::StateFormatError for a truncated, corrupt, foreign or other-version file.
Checkpoint decode_checkpoint(std::string_view bytes, const std::string& what);

// The state of a run (section "run"), every scenario's (run_loop.hpp): the loop's time and step counters and
// output schedule, the rows already written, and the parts of the summary decided before the loop. The run
// loop works on this struct itself; a checkpoint is its encoding.
struct RunState {
  double next_series = 0.0, next_snapshot = 0.0;
  std::uint64_t snapshot_index = 0;
  std::uint64_t steps = 0;  // the scenario's advances (settling: CFD steps)
  // The kinetic-energy rest window of a collapse (start time, -1 when moving; armed once the grains moved)
  // and the early end at rest of any scenario.
  double rest_since = -1.0;
  bool rest_armed = false, stopped_at_rest = false;
  bool events_done = false;  // this time's series row and snapshot were already taken (a stop mid-iteration)
  collapse::CollapseMeasures last;  // a collapse's newest measures
  // Summary parts decided before the loop.
  double phi0_achieved = 0.0;
  double phi0_spread = 0.0, phi0_min = 0.0, phi0_max = 0.0, fill_friction = 0.0, fill_rolling_friction = 0.0;
  bool packing_from_cache = false;
  double packing_wall_s = 0.0;
  double wall_s = 0.0;  // wall time spent on the run up to this checkpoint (all earlier segments)
  std::vector<std::string> warnings;
  // Rows already written: series (row-major, `series_names.size()` values a row) and a collapse's profiles.
  std::vector<std::string> series_names;
  std::vector<double> series_rows;
  bool profile_bins_written = false;
  std::vector<double> profile_x, profile_T, profile_h;  // h: profile_T.size() rows of profile_x.size()
  // Water surface rows of a submerged run beside profile_h (same shape); empty for a dry run.
  std::vector<double> profile_eta;
};

std::string encode_run_state(const RunState& s);
RunState decode_run_state(std::string_view bytes, const std::string& what);

// The grains of one snapshot, as written to the result file (the grid fields are recomputed from them).
struct SnapshotRecord {
  double t = 0.0, T = 0.0;
  dem::ParticleStore particles;  // id, x, y, z, vx, vy, vz, radius, color only
  // The grid fields of a submerged run's snapshot (from the water, which a resume cannot recompute for an
  // earlier time); empty for a dry run, whose solid fraction is recomputed from the grains.
  struct Field {
    std::string name, units;
    std::vector<std::uint64_t> dims;
    std::vector<double> values;
  };
  std::vector<Field> fields;
};

// A directory of checkpoints and snapshot records. Nothing in it comes from a request: the caller names
// the directory, the file names are made here.
class CheckpointStore {
 public:
  explicit CheckpointStore(std::filesystem::path dir, std::size_t keep = 2);
  const std::filesystem::path& dir() const { return dir_; }

  // Writes checkpoint `c` atomically as the next sequence number and removes all but the newest `keep`.
  std::filesystem::path write(Checkpoint c);
  // The newest checkpoint that reads and verifies; damaged ones are skipped (each skip appends a note).
  // Throws CheckpointMismatch when the newest readable one belongs to another run. nullopt: none.
  std::optional<Checkpoint> load_newest(const CheckpointIdentity& expected, std::vector<std::string>& notes);

  void write_snapshot(std::uint64_t k, const SnapshotRecord& s);
  SnapshotRecord read_snapshot(std::uint64_t k) const;  // throws dem::StateFormatError when missing/damaged

  // Removes the checkpoints and snapshot records (after a successful run), and the directory when empty.
  void remove_all();

  std::uint64_t written() const { return written_; }

 private:
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> checkpoints() const;  // oldest first
  std::filesystem::path dir_;
  std::size_t keep_;
  std::uint64_t next_sequence_ = 1;
  std::uint64_t written_ = 0;
};

// Writes `bytes` to `path` atomically: a unique temporary name in the same directory, fsync, rename.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

// The wall-clock interval between periodic checkpoints when RunOptions leaves it unset: 60 s, or the
// environment variable GRAINFLOW_CHECKPOINT_INTERVAL_S (seconds, 0..1e6; executors and tests). Throws
// std::invalid_argument naming the variable when it is not such a number.
double default_checkpoint_interval_s();

// The wall time from one periodic checkpoint to the next: the interval asked for, but at least 19 times what
// the last checkpoint took (`cost_s`), so checkpoints stay within 5 % of the run's wall time however large
// the run (a whole state gathered from MPI ranks at 1M grains takes seconds). An interval of 0 (after every
// engine chunk, as tests ask) is kept as it is.
double checkpoint_wait_s(double interval_s, double cost_s);

}  // namespace grainflow::run
