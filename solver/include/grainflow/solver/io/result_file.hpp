#pragma once
// The HDF5 result file of one run (layout documented in api/result_format.md):
//   root attributes  spec, spec_hash, grainflow_version, threads, wall_time_s, status, provenance
//   /series/<name>   equal-length 1-D series, one value per series interval, each with a `units` attribute
//   /profiles/       x (bins), T (times), h (times x bins), eta (times x bins, submerged runs)
//   /snapshots/<k>/  attributes t, T; particles/{id, position, velocity, radius, strip};
//                    fields/{solid_fraction, alpha_water, velocity, pressure_dynamic}
// The writer works on `<path>.partial` and renames it to `<path>` in finish(): a crash never leaves a
// corrupt file where a finished result is expected.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace grainflow::io {

struct SnapshotParticles {
  std::span<const std::uint32_t> id;
  std::span<const double> position;  // N x 3, row-major
  std::span<const double> velocity;  // N x 3
  std::span<const double> radius;
  std::span<const std::int32_t> strip;
};

struct SnapshotField {
  std::string name;  // solid_fraction, alpha_water, velocity, pressure_dynamic
  std::string units;
  std::vector<std::size_t> dims;  // {nz, ny, nx} or {nz, ny, nx, 3}
  std::span<const double> values;
};

class ResultWriter {
 public:
  explicit ResultWriter(std::filesystem::path final_path);
  ~ResultWriter();  // closes; leaves the .partial file (never the final name) when finish() was not called
  ResultWriter(const ResultWriter&) = delete;
  ResultWriter& operator=(const ResultWriter&) = delete;

  void set_attribute(const std::string& name, const std::string& value);
  void set_attribute(const std::string& name, double value);
  void set_attribute(const std::string& name, std::int64_t value);

  // Declares a series before the first append; all declared series grow together.
  void declare_series(const std::string& name, const std::string& units);
  // Appends one value to every declared series (missing names are an error: equal lengths always).
  void append_series(const std::map<std::string, double>& row);
  std::size_t series_length() const;

  // Profiles: bin centres once, then one row per series time.
  void set_profile_bins(std::span<const double> x);
  void append_profile(double T, std::span<const double> h, std::span<const double> eta = {});

  // Snapshot k (0, 1, 2, ...) with its time in s and in T.
  void write_snapshot(std::size_t k, double t, double T, const SnapshotParticles& particles,
                      const std::vector<SnapshotField>& fields);

  // Geometry of the grid fields (cell-centred, x fastest), for the XDMF sidecar.
  void set_grid(const double origin[3], const double spacing[3]);

  // Flushes, closes and renames to the final path; writes `<path without .h5>.xmf` beside it so ParaView
  // opens the snapshots (grains as points with their fields, grid fields as cells) without a script.
  void finish();

  const std::filesystem::path& partial_path() const { return partial_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path final_;
  std::filesystem::path partial_;
};

// Reading back (tests, the daemon's series/snapshot routes, validation scripts).
class ResultReader {
 public:
  explicit ResultReader(const std::filesystem::path& path);
  ~ResultReader();
  ResultReader(const ResultReader&) = delete;
  ResultReader& operator=(const ResultReader&) = delete;

  std::string string_attribute(const std::string& name) const;
  double number_attribute(const std::string& name) const;
  std::vector<std::string> series_names() const;
  std::vector<double> series(const std::string& name) const;
  std::string series_units(const std::string& name) const;
  std::vector<double> dataset(const std::string& path, std::vector<std::size_t>* dims = nullptr) const;
  std::size_t snapshot_count() const;

 private:
  long long file_ = -1;
};

}  // namespace grainflow::io
