#pragma once
// Helpers shared by the fluid tests: CSV reference data and linear interpolation in a time series.
#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grainflow::fluid::testing {

// Reads a two-column CSV with '#' comment lines and one header row.
inline std::vector<std::pair<double, double>> read_csv2(const std::string& relative) {
  const std::string path = std::string(GRAINFLOW_SOURCE_DIR) + "/" + relative;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::vector<std::pair<double, double>> rows;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    double a, b;
    if (ss >> a >> b) rows.emplace_back(a, b);
  }
  return rows;
}

// Reads a CSV with '#' comment lines and one header row into rows of numbers.
inline std::vector<std::vector<double>> read_csv(const std::string& relative) {
  const std::string path = std::string(GRAINFLOW_SOURCE_DIR) + "/" + relative;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::vector<std::vector<double>> rows;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    std::vector<double> r;
    double v;
    while (ss >> v) r.push_back(v);
    rows.push_back(r);
  }
  return rows;
}

// Linear interpolation of y(x) from samples sorted by x.
inline double interp(const std::vector<std::pair<double, double>>& s, double x) {
  if (s.empty()) return 0.0;
  if (x <= s.front().first) return s.front().second;
  for (std::size_t i = 1; i < s.size(); ++i)
    if (x <= s[i].first) {
      const double t = (x - s[i - 1].first) / (s[i].first - s[i - 1].first);
      return s[i - 1].second + t * (s[i].second - s[i - 1].second);
    }
  return s.back().second;
}

}  // namespace grainflow::fluid::testing
