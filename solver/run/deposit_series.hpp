#pragma once
// The deposit fronts and the rest criterion of a collapse run, as series columns and summary fields
// (collapse/front.hpp, collapse/rest_criterion.hpp, api/result_format.md). The run loop calls measure() at
// each series output time, after the columns of collapse_series; nothing here runs per DEM step.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "checkpoint.hpp"
#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/collapse/front.hpp"
#include "grainflow/solver/collapse/rest_criterion.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {

class DepositSeries {
 public:
  // gate_clear_T: when the gate has left the column (rest detection is armed after it); phi0: the
  // packing's, as the surface profile's.
  DepositSeries(const api::JobSpec& spec, double gate_clear_T, double phi0);

  // The columns this adds to /series/, with their units, in order.
  static const std::vector<std::pair<std::string, std::string>>& columns();

  // The grains' deposit fronts and bulk speed at time T (collapse::measure_grains, over the profile
  // settings this was made with; max_height: the surface profile's maximum): adds the columns to `row` and
  // feeds the rest criterion.
  void measure(const collapse::DepositFront& front, double bulk_speed, double T, double max_height,
               std::map<std::string, double>& row);
  // A resumed run: feeds the rows written before the checkpoint again, so the state is that of an
  // uninterrupted run.
  void replay(const RunState& rows);

  // The deposit criterion holds (stop_at_rest with numerics.rest_criterion = deposit ends the run).
  bool at_rest() const { return detector_.at_rest(); }
  // Final fronts, T_stop and the criterion's description into the summary.
  void fill(RunSummary& summary) const;
  // The criterion in words with its thresholds (summary field and result attribute `rest_criterion`).
  std::string criterion() const;

 private:
  void feed(double T, double max_height, const std::map<std::string, double>& row);
  double l0_, h0_, d_;
  collapse::ProfileSettings profile_;  // as the run loop's surface profile
  double speed_threshold_;
  collapse::RestDetector detector_;
  std::map<std::string, double> last_;  // the newest row's columns
};

}  // namespace grainflow::run
