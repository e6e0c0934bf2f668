#include "run_loop.hpp"

#include <algorithm>
#include <chrono>
#include <optional>
#include <stdexcept>

#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/build_info.hpp"
#include "result_provenance.hpp"
#include "scoped_omp_threads.hpp"

namespace grainflow::run {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

int effective_threads(const api::JobSpec& spec, const RunOptions& options) {
  return options.threads > 0 ? options.threads : static_cast<int>(spec.numerics.threads);
}

// What a resumed run starts from: the newest valid checkpoint and its decoded "run" section.
struct Resume {
  Checkpoint checkpoint;
  RunState state;
  std::string what;
};

class RunLoop {
 public:
  RunLoop(const api::JobSpec& spec, const RunOptions& options)
      : spec_(spec), options_(options), threads_(effective_threads(spec, options)), team_(threads_) {}
  RunSummary run(const MakeScenario& make);

 private:
  bool cancelled() const { return options_.cancel && options_.cancel->load(std::memory_order_relaxed); }
  void report(const Progress& p) const {
    if (options_.on_progress) options_.on_progress(p);
  }
  void notice(const std::string& m) const {
    if (options_.on_notice) options_.on_notice(m);
  }
  void open_checkpoints();
  void find_resume();
  void open_result();
  void loop();
  void outputs(double t);
  void report_progress();
  void checkpoint(bool events_done);
  RunSummary finish();

  const api::JobSpec& spec_;
  const RunOptions& options_;
  const int threads_;
  const ScopedOmpThreads team_;  // the fluid's loops too
  const Clock::time_point start_ = Clock::now();
  const std::string started_at_ = utc_now();
  CheckpointIdentity identity_;
  std::optional<CheckpointStore> store_;
  double checkpoint_interval_ = 0.0;
  double checkpoint_wait_ = 0.0;  // until the next periodic one: checkpoint_wait_s(interval, last cost)
  std::optional<Resume> resume_;
  double prior_wall_s_ = 0.0;  // of the segments before the checkpoint this run continues from
  RunState state_;             // the run state: what a checkpoint holds
  RunSummary summary_;
  std::unique_ptr<Scenario> scenario_;
  std::optional<io::ResultWriter> writer_;
  double series_dt_ = 0.0, snapshot_dt_ = 0.0;
  Clock::time_point loop_start_, last_report_, last_checkpoint_;
  std::uint64_t particle_steps0_ = 0;
};

RunSummary RunLoop::run(const MakeScenario& make) {
  open_checkpoints();
  if (resume_) {
    state_ = std::move(resume_->state);
    prior_wall_s_ = state_.wall_s;
    summary_.phi0_achieved = state_.phi0_achieved;
    summary_.phi0_spread = state_.phi0_spread;
    summary_.phi0_min = state_.phi0_min;
    summary_.phi0_max = state_.phi0_max;
    summary_.fill_friction = state_.fill_friction;
    summary_.fill_rolling_friction = state_.fill_rolling_friction;
    summary_.packing_from_cache = state_.packing_from_cache;
    summary_.packing_wall_s = state_.packing_wall_s;
    summary_.warnings = state_.warnings;
    summary_.resumed_from_T = resume_->checkpoint.T;
  }
  const ScenarioSetup setup{spec_,
                            options_,
                            threads_,
                            resume_ ? &resume_->checkpoint : nullptr,
                            resume_ ? resume_->what : std::string(),
                            [this](const Progress& p) { report(p); },
                            [this] { return cancelled(); },
                            [this] { return seconds_since(start_); }};
  scenario_ = make(setup, state_, summary_);
  if (!scenario_) return summary_;  // cancelled before there was anything to write
  series_dt_ = spec_.output.series_interval_T * scenario_->time_scale();
  snapshot_dt_ = spec_.output.snapshot_interval_T * scenario_->time_scale();
  open_result();
  loop();
  return finish();
}

void RunLoop::open_checkpoints() {
  const auto threads = static_cast<std::int64_t>(threads_ > 0 ? threads_ : solver::build_info().max_threads);
  identity_ = checkpoint_identity(api::spec_hash(spec_), threads);
  if (options_.checkpoint_dir.empty()) return;
  checkpoint_interval_ =
      options_.checkpoint_interval_s < 0.0 ? default_checkpoint_interval_s() : options_.checkpoint_interval_s;
  checkpoint_wait_ = checkpoint_interval_;
  store_.emplace(options_.checkpoint_dir);
  if (options_.resume) find_resume();
}

void RunLoop::find_resume() {
  std::vector<std::string> notes;
  auto c = store_->load_newest(identity_, notes);
  for (const auto& m : notes) notice(m);
  if (!c) {
    notice("no checkpoint in " + store_->dir().string() + ": starting from the beginning");
    return;
  }
  const std::string what = "checkpoint " + std::to_string(c->sequence) + " in " + store_->dir().string();
  const std::string* run_bytes = c->section("run");
  if (!run_bytes) throw dem::StateFormatError(what + " lacks its \"run\" section");
  RunState state = decode_run_state(*run_bytes, what);
  for (std::uint64_t k = 0; k < state.snapshot_index; ++k) store_->read_snapshot(k);  // all there and whole
  notice("resuming from " + what + " at T = " + std::to_string(c->T));
  resume_.emplace(Resume{std::move(*c), std::move(state), what});
}

// The result file: the scenario's grid and datasets, the series columns, and for a resumed run everything
// written before the checkpoint.
void RunLoop::open_result() {
  writer_.emplace(options_.output);
  io::ResultWriter& writer = *writer_;
  scenario_->configure(writer);
  const SeriesColumns columns = scenario_->series_columns();
  for (const auto& [name, units] : columns) writer.declare_series(name, units);
  if (!resume_) {
    for (const auto& [name, units] : columns) state_.series_names.push_back(name);
    return;
  }
  scenario_->replay(writer, state_);
  const std::size_t cols = state_.series_names.size();
  for (std::size_t i = 0; cols > 0 && i < state_.series_rows.size() / cols; ++i) {
    SeriesRow row;
    for (std::size_t c = 0; c < cols; ++c) row[state_.series_names[c]] = state_.series_rows[i * cols + c];
    writer.append_series(row);
  }
  for (std::uint64_t k = 0; k < state_.snapshot_index; ++k)
    scenario_->write_snapshot(writer, k, store_->read_snapshot(k));
}

void RunLoop::loop() {
  loop_start_ = last_report_ = last_checkpoint_ = Clock::now();
  particle_steps0_ = scenario_->particle_steps();
  const double end_time = scenario_->end_time(), tolerance = scenario_->time_tolerance();
  bool skip_outputs = state_.events_done;  // a resume after a stop mid-iteration: this time's are written
  const auto keep_going = [this] {
    report_progress();
    return !cancelled();
  };
  for (;;) {
    const double t = scenario_->time();
    if (!skip_outputs) outputs(t);
    skip_outputs = false;
    if (scenario_->at_rest(state_) || t >= end_time - tolerance || cancelled()) break;
    scenario_->advance(std::min({state_.next_series, state_.next_snapshot, end_time}), keep_going);
    ++state_.steps;
    report_progress();
    if (store_ && seconds_since(last_checkpoint_) >= checkpoint_wait_) checkpoint(false);
  }
  if (store_ && cancelled()) checkpoint(true);  // "checkpoint now" on cancel / SIGTERM
}

// The series row and the snapshot due at time t.
void RunLoop::outputs(double t) {
  const double tolerance = scenario_->time_tolerance();
  if (t >= state_.next_series - tolerance) {
    const SeriesRow row = scenario_->measure(*writer_, state_, store_.has_value());
    writer_->append_series(row);
    if (store_)
      for (const auto& name : state_.series_names) state_.series_rows.push_back(row.at(name));
    state_.next_series += series_dt_;
  }
  if (t >= state_.next_snapshot - tolerance) {
    const SnapshotRecord record = scenario_->snapshot();
    if (store_) store_->write_snapshot(state_.snapshot_index, record);
    scenario_->write_snapshot(*writer_, state_.snapshot_index++, record);
    state_.next_snapshot += snapshot_dt_;
  }
}

void RunLoop::report_progress() {
  if (seconds_since(last_report_) < options_.progress_interval_s) return;
  last_report_ = Clock::now();
  const double wall = seconds_since(loop_start_), t = scenario_->time();
  const double fraction = std::min(1.0, t / scenario_->end_time());
  const auto particle_steps = static_cast<double>(scenario_->particle_steps() - particle_steps0_);
  Progress p{scenario_->phase(),
             fraction,
             t,
             t / scenario_->time_scale(),
             seconds_since(start_),
             fraction > 0.0 ? wall * (1.0 - fraction) / fraction : 0.0,
             wall > 0.0 ? particle_steps / wall : 0.0,
             nullptr,
             nullptr};
  p.ranks = scenario_->ranks_progress();
  report(p);
}

void RunLoop::checkpoint(bool events_done) {
  const Clock::time_point begun = Clock::now();
  state_.events_done = events_done;
  state_.phi0_achieved = summary_.phi0_achieved;
  state_.phi0_spread = summary_.phi0_spread;
  state_.phi0_min = summary_.phi0_min;
  state_.phi0_max = summary_.phi0_max;
  state_.fill_friction = summary_.fill_friction;
  state_.fill_rolling_friction = summary_.fill_rolling_friction;
  state_.packing_from_cache = summary_.packing_from_cache;
  state_.packing_wall_s = summary_.packing_wall_s;
  state_.wall_s = prior_wall_s_ + seconds_since(start_);
  state_.warnings = summary_.warnings;
  Checkpoint c;
  c.identity = identity_;
  c.t = scenario_->time();
  c.T = c.t / scenario_->time_scale();
  c.set_section("run", encode_run_state(state_));
  scenario_->save(c);
  store_->write(std::move(c));
  last_checkpoint_ = Clock::now();
  checkpoint_wait_ = checkpoint_wait_s(checkpoint_interval_, seconds_since(begun));
}

RunSummary RunLoop::finish() {
  summary_.collapse_wall_s = seconds_since(loop_start_);
  summary_.status = cancelled() ? "cancelled" : "succeeded";
  summary_.final_t = scenario_->time();
  summary_.final_T = summary_.final_t / scenario_->time_scale();
  scenario_->finish(summary_, state_);
  report(Progress{"writing", 1.0, summary_.final_t, summary_.final_T, seconds_since(start_), 0.0, 0.0,
                  nullptr, nullptr});
  summary_.wall_time_s = prior_wall_s_ + seconds_since(start_);
  if (store_) summary_.checkpoints_written = store_->written();
  write_provenance(*writer_, spec_, summary_, threads_, started_at_);
  scenario_->write_attributes(*writer_, state_);
  if (summary_.resumed_from_T >= 0.0) writer_->set_attribute("resumed_from_T", summary_.resumed_from_T);
  writer_->finish();
  if (store_ && summary_.status == "succeeded") store_->remove_all();  // the result replaces them
  return summary_;
}

}  // namespace

RunSummary run_scenario(const api::JobSpec& spec, const RunOptions& options, const MakeScenario& make) {
  RunLoop loop(spec, options);
  return loop.run(make);
}

SnapshotRecord snapshot_record(double t, double T, const dem::ParticleStore& p,
                               const std::vector<io::SnapshotField>& fields) {
  SnapshotRecord r{t, T, {}, {}};
  for (const auto& f : fields)
    r.fields.push_back({f.name, f.units, std::vector<std::uint64_t>(f.dims.begin(), f.dims.end()),
                        std::vector<double>(f.values.begin(), f.values.end())});
  r.particles.id = p.id;
  r.particles.x = p.x;
  r.particles.y = p.y;
  r.particles.z = p.z;
  r.particles.vx = p.vx;
  r.particles.vy = p.vy;
  r.particles.vz = p.vz;
  r.particles.radius = p.radius;
  r.particles.color = p.color;
  return r;
}

std::vector<io::SnapshotField> field_views(const SnapshotRecord& record) {
  std::vector<io::SnapshotField> fields;
  for (const auto& f : record.fields)
    fields.push_back({f.name, f.units, std::vector<std::size_t>(f.dims.begin(), f.dims.end()), f.values});
  return fields;
}

void write_record(io::ResultWriter& writer, std::size_t k, const SnapshotRecord& record,
                  const std::vector<io::SnapshotField>& fields) {
  const dem::ParticleStore& p = record.particles;
  const std::size_t n = p.id.size();
  std::vector<double> position(3 * n), velocity(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    position[3 * i] = p.x[i];
    position[3 * i + 1] = p.y[i];
    position[3 * i + 2] = p.z[i];
    velocity[3 * i] = p.vx[i];
    velocity[3 * i + 1] = p.vy[i];
    velocity[3 * i + 2] = p.vz[i];
  }
  writer.write_snapshot(k, record.t, record.T, {p.id, position, velocity, p.radius, p.color}, fields);
}

const std::string& required_section(const Checkpoint& c, const char* name, const std::string& what,
                                    const char* scenario) {
  const std::string* bytes = c.section(name);
  if (!bytes)
    throw dem::StateFormatError(what + " lacks the \"" + name + "\" section that " + scenario +
                                " continues from");
  return *bytes;
}

void restore_or_mismatch(const std::function<void()>& restore) {
  try {
    restore();
  } catch (const std::invalid_argument& e) {
    throw CheckpointMismatch(std::string("the checkpoint does not fit this run: ") + e.what());
  }
}

}  // namespace grainflow::run
