#pragma once
// The one run loop of every scenario (collapse, settling, dam break). A Scenario holds what is particular to
// a case: its engines (DEM, fluid, coupling), what it measures into a series row, its snapshots, how it
// advances to the next output time, and the checkpoint sections of its engines. run_scenario() owns the
// rest, once for all of them: the time and step counters and the output schedule (RunState), progress with
// ETA and particle-steps/s, cancellation, checkpoints (cadence, stop checkpoint, resume and the replay of
// the output already written), the early end at rest, the summary's common fields and the provenance.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "checkpoint.hpp"
#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {

using SeriesColumns = std::vector<std::pair<std::string, std::string>>;  // name, units
using SeriesRow = std::map<std::string, double>;

class Scenario {
 public:
  virtual ~Scenario() = default;

  virtual const char* phase() const = 0;  // the Progress phase while it runs: collapse, settling, dam_break
  virtual double time() const = 0;        // simulated time t [s]
  virtual double time_scale() const = 0;  // T = t / time_scale
  virtual double end_time() const = 0;    // [s]
  // An output (or the end) is due once t >= its time - time_tolerance(): half the DEM step for a scenario
  // that lands on its output times in whole DEM steps, a rounding margin for one whose free steps pass them.
  virtual double time_tolerance() const = 0;
  virtual std::uint64_t particle_steps() const = 0;  // grain-steps taken by this process so far
  // The Progress field `ranks` of a run on MPI ranks; null on one process.
  virtual nlohmann::json ranks_progress() const { return nullptr; }

  // The /series/ columns, in order; the grid and what else the result file holds before the first output.
  virtual SeriesColumns series_columns() const = 0;
  virtual void configure(io::ResultWriter& writer) = 0;
  // A resumed run: writes again what the scenario wrote beyond the series rows and snapshots (the profiles)
  // and brings the state it derives from the rows (the deposit rest criterion) up to the checkpoint.
  virtual void replay(io::ResultWriter& writer, const RunState& state) = 0;

  // The series row of this time (its extra datasets, such as profiles, written to `writer`); may set
  // state.stopped_at_rest and the scenario's fields of `state`. keep_rows: the run is checkpointed.
  virtual SeriesRow measure(io::ResultWriter& writer, RunState& state, bool keep_rows) = 0;
  virtual SnapshotRecord snapshot() = 0;
  // Snapshot k into the result file, from a record of snapshot() (now or from the checkpoint directory).
  virtual void write_snapshot(io::ResultWriter& writer, std::size_t k, const SnapshotRecord& record) = 0;
  // The run may end now (its rest criterion, when numerics.stop_at_rest asks for it).
  virtual bool at_rest(const RunState& state) const = 0;
  // Towards next_output (the next series, snapshot or end time): one engine chunk or one CFD step.
  // keep_going() reports progress and says whether to go on; a scenario that advances in several steps
  // asks it between them.
  virtual void advance(double next_output, const std::function<bool()>& keep_going) = 0;

  // The sections of its engines ("dem", "fluid", "coupling") beside the loop's "run".
  virtual void save(Checkpoint& checkpoint) const = 0;
  // The summary fields of the scenario (final measures, warnings) and its result attributes.
  virtual void finish(RunSummary& summary, const RunState& state) = 0;
  virtual void write_attributes(io::ResultWriter& writer, const RunState& state) const = 0;
};

// What a scenario is made from: the spec and options, the thread count, the checkpoint it continues from
// (nullptr for a fresh start; its "run" section already decoded into the RunState given to the factory),
// and the loop's progress report and cancellation (for the collapse's packing).
struct ScenarioSetup {
  const api::JobSpec& spec;
  const RunOptions& options;
  int threads = 0;
  const Checkpoint* resume = nullptr;
  std::string what;  // names the checkpoint in messages
  std::function<void(const Progress&)> report;
  std::function<bool()> cancelled;
  std::function<double()> wall_s;  // wall time of this process's run so far
};

// Makes the scenario; fills the summary's set-up fields (grains, packing, warnings of a fresh start). A
// nullptr ends the run without a result file (cancelled while packing; the summary says so).
using MakeScenario = std::function<std::unique_ptr<Scenario>(const ScenarioSetup&, RunState&, RunSummary&)>;

RunSummary run_scenario(const api::JobSpec& spec, const RunOptions& options, const MakeScenario& make);

// The collapse (job_runner.cpp), the settling grain (coupled_case.cpp), the dam break (dam_break_case.cpp).
std::unique_ptr<Scenario> make_collapse(const ScenarioSetup& setup, RunState& state, RunSummary& summary);
std::unique_ptr<Scenario> make_settling(const ScenarioSetup& setup, RunState& state, RunSummary& summary);
std::unique_ptr<Scenario> make_dam_break(const ScenarioSetup& setup, RunState& state, RunSummary& summary);

// Snapshots as records (checkpoint.hpp): the grains of `p` and copies of `fields`, and back to the views
// the result writer takes. write_record() writes the grains of the record with `fields`.
SnapshotRecord snapshot_record(double t, double T, const dem::ParticleStore& p,
                               const std::vector<io::SnapshotField>& fields);
std::vector<io::SnapshotField> field_views(const SnapshotRecord& record);
void write_record(io::ResultWriter& writer, std::size_t k, const SnapshotRecord& record,
                  const std::vector<io::SnapshotField>& fields);

// A checkpoint's section, or a dem::StateFormatError naming the checkpoint and the scenario that needs it.
const std::string& required_section(const Checkpoint& c, const char* name, const std::string& what,
                                    const char* scenario);
// Restores through `restore`, turning std::invalid_argument (a state of another grid or grain count) into
// CheckpointMismatch.
void restore_or_mismatch(const std::function<void()>& restore);

}  // namespace grainflow::run
