#include "deposit_series.hpp"

#include <cmath>
#include <cstdio>
#include "grainflow/api/physical_constants.hpp"

namespace grainflow::run {
namespace {

constexpr double gravity = physical_constants::gravity;

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

}  // namespace

DepositSeries::DepositSeries(const api::JobSpec& spec, double gate_clear_T, double phi0)
    : l0_(spec.column.l0),
      h0_(spec.column.h0),
      d_(spec.grains.diameter),
      profile_([&] {
        collapse::ProfileSettings p;  // as the run loop's profile settings
        p.tank_length = spec.tank.length;
        p.slab_width = spec.tank.width;
        p.grain_diameter = spec.grains.diameter;
        p.phi0 = phi0;
        return p;
      }()),
      speed_threshold_(spec.numerics.rest_speed * std::sqrt(gravity * spec.grains.diameter)),
      detector_([&] {
        collapse::RestSettings s;
        s.window_T = spec.numerics.rest_window_T;
        s.front_tolerance = collapse::profile_bin_width(profile_);
        s.height_tolerance = spec.grains.diameter;
        s.speed_threshold = speed_threshold_;
        s.armed_after_T = gate_clear_T;
        return s;
      }()) {}

const std::vector<std::pair<std::string, std::string>>& DepositSeries::columns() {
  static const std::vector<std::pair<std::string, std::string>> c = {
      {"front_deposit_x", "m"},
      {"runout_deposit_over_l0", "1"},
      {"runout_deposit_over_h0", "1"},
      {"front_x99", "m"},
      {"front_x999", "m"},
      {"runout_x99_over_l0", "1"},
      {"runout_x999_over_l0", "1"},
      {"mean_speed", "m/s"},
  };
  return c;
}

void DepositSeries::measure(const collapse::DepositFront& f, double bulk_speed, double T, double max_height,
                            std::map<std::string, double>& row) {
  row["front_deposit_x"] = f.connected_x;
  row["runout_deposit_over_l0"] = (f.connected_x - l0_) / l0_;
  row["runout_deposit_over_h0"] = (f.connected_x - l0_) / h0_;
  row["front_x99"] = f.x99;
  row["front_x999"] = f.x999;
  row["runout_x99_over_l0"] = (f.x99 - l0_) / l0_;
  row["runout_x999_over_l0"] = (f.x999 - l0_) / l0_;
  row["mean_speed"] = bulk_speed;
  feed(T, max_height, row);
}

void DepositSeries::feed(double T, double max_height, const std::map<std::string, double>& row) {
  for (const auto& [name, units] : columns()) last_[name] = row.at(name);
  last_["max_height"] = max_height;
  detector_.add({T, row.at("front_deposit_x"), max_height, row.at("mean_speed")});
}

void DepositSeries::replay(const RunState& rows) {
  const std::size_t cols = rows.series_names.size();
  if (cols == 0) return;
  for (std::size_t i = 0; i < rows.series_rows.size() / cols; ++i) {
    std::map<std::string, double> row;
    for (std::size_t c = 0; c < cols; ++c) row[rows.series_names[c]] = rows.series_rows[i * cols + c];
    feed(row.at("T"), row.at("max_height"), row);
  }
}

std::string DepositSeries::criterion() const {
  return "deposit: connected-deposit front within one profile bin and maximum height within d = " +
         number(d_) + " m for DeltaT >= " + number(detector_.settings().window_T) +
         ", mass-weighted mean grain speed below " + number(speed_threshold_) +
         " m/s (rest_speed sqrt(g d)); "
         "armed after T = " +
         number(detector_.settings().armed_after_T);
}

void DepositSeries::fill(RunSummary& summary) const {
  auto value = [this](const char* name) {
    const auto it = last_.find(name);
    return it == last_.end() ? 0.0 : it->second;
  };
  summary.final_front_deposit_x = value("front_deposit_x");
  summary.final_runout_deposit_over_l0 = value("runout_deposit_over_l0");
  summary.final_runout_deposit_over_h0 = value("runout_deposit_over_h0");
  summary.final_runout_x99_over_l0 = value("runout_x99_over_l0");
  summary.final_runout_x999_over_l0 = value("runout_x999_over_l0");
  summary.T_stop = detector_.T_stop();
  summary.rest_criterion = criterion();
}

}  // namespace grainflow::run
