#include "grainflow/solver/io/result_file.hpp"

#include <hdf5.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace grainflow::io {
namespace {

// Every HDF5 call that can fail goes through check(): a failure becomes an exception naming the step.
hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  return id;
}
void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5: cannot " + what);
}

// RAII for an HDF5 identifier with its close function.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void write_string_attribute(hid_t object, const std::string& name, const std::string& value) {
  Handle type(check(H5Tcopy(H5T_C_S1), "copy string type"), H5Tclose);
  check_status(H5Tset_size(type, value.empty() ? 1 : value.size()), "size string type");
  check_status(H5Tset_strpad(type, H5T_STR_NULLPAD), "pad string type");
  Handle space(check(H5Screate(H5S_SCALAR), "create scalar space"), H5Sclose);
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
  Handle attribute(check(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                         "create attribute " + name),
                   H5Aclose);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  check_status(H5Awrite(attribute, type, padded.data()), "write attribute " + name);
}

template <typename T>
void write_scalar_attribute(hid_t object, const std::string& name, hid_t type, T value) {
  Handle space(check(H5Screate(H5S_SCALAR), "create scalar space"), H5Sclose);
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
  Handle attribute(check(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                         "create attribute " + name),
                   H5Aclose);
  check_status(H5Awrite(attribute, type, &value), "write attribute " + name);
}

hid_t create_group(hid_t parent, const std::string& name) {
  return check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               "create group " + name);
}

// A chunked, deflate-compressed dataset written in one go.
template <typename T>
void write_dataset(hid_t parent, const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
                   const T* data, const std::string& units) {
  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "create space"),
               H5Sclose);
  Handle properties(check(H5Pcreate(H5P_DATASET_CREATE), "create properties"), H5Pclose);
  hsize_t elements = 1;
  for (hsize_t d : dims) elements *= d;
  if (elements > 0) {
    std::vector<hsize_t> chunk = dims;
    // Chunks of at most ~64k elements along the first dimension.
    hsize_t row = elements / dims[0];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], 65536 / std::max<hsize_t>(1, row)));
    check_status(H5Pset_chunk(properties, static_cast<int>(chunk.size()), chunk.data()), "set chunk");
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) check_status(H5Pset_deflate(properties, 4), "set deflate");
  }
  Handle dataset(check(H5Dcreate2(parent, name.c_str(), type, space, H5P_DEFAULT, properties, H5P_DEFAULT),
                       "create dataset " + name),
                 H5Dclose);
  if (elements > 0)
    check_status(H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
  write_string_attribute(dataset, "units", units);
}

// A 1-D or 2-D dataset that grows along its first dimension.
struct GrowingDataset {
  hid_t id = -1;
  hsize_t rows = 0;
  hsize_t columns = 0;  // 0 = 1-D

  void create(hid_t parent, const std::string& name, hsize_t cols, const std::string& units) {
    columns = cols;
    const int rank = columns ? 2 : 1;
    hsize_t dims[2] = {0, columns}, maxdims[2] = {H5S_UNLIMITED, columns}, chunk[2] = {256, columns};
    if (!columns) chunk[0] = 1024;
    Handle space(check(H5Screate_simple(rank, dims, maxdims), "create space"), H5Sclose);
    Handle properties(check(H5Pcreate(H5P_DATASET_CREATE), "create properties"), H5Pclose);
    check_status(H5Pset_chunk(properties, rank, chunk), "set chunk");
    id = check(
        H5Dcreate2(parent, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, properties, H5P_DEFAULT),
        "create dataset " + name);
    write_string_attribute(id, "units", units);
  }

  void append(const double* values) {
    const int rank = columns ? 2 : 1;
    hsize_t new_dims[2] = {rows + 1, columns};
    check_status(H5Dset_extent(id, new_dims), "extend dataset");
    Handle file_space(check(H5Dget_space(id), "get space"), H5Sclose);
    hsize_t start[2] = {rows, 0}, count[2] = {1, columns};
    check_status(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr),
                 "select row");
    hsize_t row_dims[1] = {columns ? columns : 1};
    Handle memory_space(check(H5Screate_simple(1, row_dims, nullptr), "create row space"), H5Sclose);
    check_status(H5Dwrite(id, H5T_NATIVE_DOUBLE, memory_space, file_space, H5P_DEFAULT, values),
                 "append row");
    ++rows;
    (void)rank;
  }

  void close() {
    if (id >= 0) H5Dclose(id);
    id = -1;
  }
};

}  // namespace

struct ResultWriter::Impl {
  hid_t file = -1;
  hid_t series_group = -1;
  hid_t profiles_group = -1;
  hid_t snapshots_group = -1;
  std::map<std::string, GrowingDataset> series;
  GrowingDataset profile_T, profile_h, profile_eta;
  std::size_t profile_bins = 0;
  // What the XDMF sidecar needs to describe each snapshot.
  struct SnapshotInfo {
    std::size_t k, particles;
    double t;
    std::vector<std::pair<std::string, std::vector<std::size_t>>> fields;
  };
  std::vector<SnapshotInfo> snapshots;
  double grid_origin[3] = {0.0, 0.0, 0.0};
  double grid_spacing[3] = {0.0, 0.0, 0.0};

  ~Impl() { close(); }
  void close() {
    for (auto& [name, d] : series) d.close();
    profile_T.close();
    profile_h.close();
    profile_eta.close();
    for (hid_t* g : {&series_group, &profiles_group, &snapshots_group})
      if (*g >= 0) {
        H5Gclose(*g);
        *g = -1;
      }
    if (file >= 0) {
      H5Fclose(file);
      file = -1;
    }
  }
};

ResultWriter::ResultWriter(std::filesystem::path final_path)
    : impl_(std::make_unique<Impl>()), final_(std::move(final_path)) {
  partial_ = final_;
  partial_ += ".partial";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions, not stderr noise
  impl_->file = check(H5Fcreate(partial_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                      "create " + partial_.string());
  impl_->series_group = create_group(impl_->file, "series");
  impl_->profiles_group = create_group(impl_->file, "profiles");
  impl_->snapshots_group = create_group(impl_->file, "snapshots");
}

ResultWriter::~ResultWriter() = default;

void ResultWriter::set_attribute(const std::string& name, const std::string& value) {
  write_string_attribute(impl_->file, name, value);
}
void ResultWriter::set_attribute(const std::string& name, double value) {
  write_scalar_attribute(impl_->file, name, H5T_NATIVE_DOUBLE, value);
}
void ResultWriter::set_attribute(const std::string& name, std::int64_t value) {
  write_scalar_attribute(impl_->file, name, H5T_NATIVE_INT64, value);
}

void ResultWriter::declare_series(const std::string& name, const std::string& units) {
  if (series_length() > 0) throw std::logic_error("series " + name + " declared after the first append");
  if (impl_->series.count(name)) throw std::logic_error("series " + name + " declared twice");
  impl_->series[name].create(impl_->series_group, name, 0, units);
}

void ResultWriter::append_series(const std::map<std::string, double>& row) {
  for (const auto& [name, d] : impl_->series)
    if (!row.count(name)) throw std::logic_error("series row misses " + name);
  for (const auto& [name, value] : row)
    if (!impl_->series.count(name)) throw std::logic_error("series " + name + " was not declared");
  for (auto& [name, d] : impl_->series) d.append(&row.at(name));
}

std::size_t ResultWriter::series_length() const {
  return impl_->series.empty() ? 0 : static_cast<std::size_t>(impl_->series.begin()->second.rows);
}

void ResultWriter::set_profile_bins(std::span<const double> x) {
  impl_->profile_bins = x.size();
  write_dataset(impl_->profiles_group, "x", H5T_NATIVE_DOUBLE, {x.size()}, x.data(), "m");
  impl_->profile_T.create(impl_->profiles_group, "T", 0, "1");
  impl_->profile_h.create(impl_->profiles_group, "h", x.size(), "m");
}

void ResultWriter::append_profile(double T, std::span<const double> h, std::span<const double> eta) {
  if (h.size() != impl_->profile_bins) throw std::logic_error("profile row has the wrong number of bins");
  impl_->profile_T.append(&T);
  impl_->profile_h.append(h.data());
  if (!eta.empty()) {
    if (eta.size() != impl_->profile_bins) throw std::logic_error("eta row has the wrong number of bins");
    if (impl_->profile_eta.id < 0) impl_->profile_eta.create(impl_->profiles_group, "eta", eta.size(), "m");
    impl_->profile_eta.append(eta.data());
  }
}

void ResultWriter::write_snapshot(std::size_t k, double t, double T, const SnapshotParticles& p,
                                  const std::vector<SnapshotField>& fields) {
  Handle snapshot(create_group(impl_->snapshots_group, std::to_string(k)), H5Gclose);
  write_scalar_attribute(snapshot, "t", H5T_NATIVE_DOUBLE, t);
  write_scalar_attribute(snapshot, "T", H5T_NATIVE_DOUBLE, T);
  Handle particles(create_group(snapshot, "particles"), H5Gclose);
  const hsize_t n = p.radius.size();
  if (p.id.size() != n || p.position.size() != 3 * n || p.velocity.size() != 3 * n || p.strip.size() != n)
    throw std::logic_error("snapshot particle arrays have inconsistent lengths");
  write_dataset(particles, "id", H5T_NATIVE_UINT32, {n}, p.id.data(), "1");
  write_dataset(particles, "position", H5T_NATIVE_DOUBLE, {n, 3}, p.position.data(), "m");
  write_dataset(particles, "velocity", H5T_NATIVE_DOUBLE, {n, 3}, p.velocity.data(), "m/s");
  write_dataset(particles, "radius", H5T_NATIVE_DOUBLE, {n}, p.radius.data(), "m");
  write_dataset(particles, "strip", H5T_NATIVE_INT32, {n}, p.strip.data(), "1");
  Handle field_group(create_group(snapshot, "fields"), H5Gclose);
  Impl::SnapshotInfo info{k, static_cast<std::size_t>(n), t, {}};
  for (const auto& f : fields) info.fields.emplace_back(f.name, f.dims);
  impl_->snapshots.push_back(std::move(info));
  for (const auto& f : fields) {
    std::vector<hsize_t> dims(f.dims.begin(), f.dims.end());
    hsize_t elements = 1;
    for (hsize_t d : dims) elements *= d;
    if (elements != f.values.size()) throw std::logic_error("field " + f.name + " has the wrong size");
    write_dataset(field_group, f.name, H5T_NATIVE_DOUBLE, dims, f.values.data(), f.units);
  }
}

void ResultWriter::set_grid(const double origin[3], const double spacing[3]) {
  for (int i = 0; i < 3; ++i) impl_->grid_origin[i] = origin[i];
  for (int i = 0; i < 3; ++i) impl_->grid_spacing[i] = spacing[i];
}

// The XDMF sidecar (XDMF 3, xdmf.org): a temporal collection with, per snapshot, a Polyvertex grid of the
// grains and, when there are grid fields, a 3DCoRectMesh with the fields as cell attributes (ZYX order of
// origin and spacing, as XDMF's CoRectMesh expects). Data stay in the HDF5 file.
void ResultWriter::finish() {
  if (impl_->file < 0) throw std::logic_error("result file already finished");
  check_status(H5Fflush(impl_->file, H5F_SCOPE_GLOBAL), "flush");
  impl_->close();
  if (!impl_->snapshots.empty()) {
    const std::string h5 = final_.filename().string();
    std::ostringstream x;
    x << "<?xml version=\"1.0\"?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
      << "  <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto& s : impl_->snapshots) {
      const std::string base = h5 + ":/snapshots/" + std::to_string(s.k);
      const std::string n = std::to_string(s.particles);
      x << "   <Grid Name=\"grains_" << s.k << "\" GridType=\"Uniform\">\n"
        << "    <Time Value=\"" << s.t << "\"/>\n"
        << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\"/>\n"
        << "    <Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"" << n
        << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << base
        << "/particles/position</DataItem></Geometry>\n";
      const auto attribute = [&](const char* name, const char* type, const char* dims, const char* number,
                                 int precision) {
        x << "    <Attribute Name=\"" << name << "\" AttributeType=\"" << type
          << "\" Center=\"Node\"><DataItem Dimensions=\"" << dims << "\" NumberType=\"" << number
          << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << base << "/particles/" << name
          << "</DataItem></Attribute>\n";
      };
      const std::string vec = n + " 3";
      attribute("velocity", "Vector", vec.c_str(), "Float", 8);
      attribute("radius", "Scalar", n.c_str(), "Float", 8);
      attribute("strip", "Scalar", n.c_str(), "Int", 4);
      attribute("id", "Scalar", n.c_str(), "UInt", 4);
      x << "   </Grid>\n";
    }
    x << "  </Grid>\n";
    if (impl_->grid_spacing[0] > 0.0 && !impl_->snapshots.front().fields.empty()) {
      x << "  <Grid Name=\"fields\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
      for (const auto& s : impl_->snapshots) {
        const auto& dims = s.fields.front().second;  // {nz, ny, nx}
        x << "   <Grid Name=\"fields_" << s.k << "\" GridType=\"Uniform\">\n"
          << "    <Time Value=\"" << s.t << "\"/>\n"
          << "    <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << dims[0] + 1 << " " << dims[1] + 1
          << " " << dims[2] + 1 << "\"/>\n"
          << "    <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
          << "     <DataItem Dimensions=\"3\" Format=\"XML\">" << impl_->grid_origin[2] << " "
          << impl_->grid_origin[1] << " " << impl_->grid_origin[0] << "</DataItem>\n"
          << "     <DataItem Dimensions=\"3\" Format=\"XML\">" << impl_->grid_spacing[2] << " "
          << impl_->grid_spacing[1] << " " << impl_->grid_spacing[0] << "</DataItem>\n    </Geometry>\n";
        for (const auto& [name, fdims] : s.fields) {
          std::string d;
          for (std::size_t v : fdims) d += (d.empty() ? "" : " ") + std::to_string(v);
          x << "    <Attribute Name=\"" << name << "\" AttributeType=\""
            << (fdims.size() == 4 ? "Vector" : "Scalar") << "\" Center=\"Cell\"><DataItem Dimensions=\"" << d
            << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":/snapshots/" << s.k
            << "/fields/" << name << "</DataItem></Attribute>\n";
        }
        x << "   </Grid>\n";
      }
      x << "  </Grid>\n";
    }
    x << " </Domain>\n</Xdmf>\n";
    auto xmf = final_;
    xmf.replace_extension(".xmf");
    auto xmf_tmp = xmf;
    xmf_tmp += ".partial";
    std::ofstream(xmf_tmp) << x.str();
    std::filesystem::rename(xmf_tmp, xmf);
  }
  std::filesystem::rename(partial_, final_);
}

// ---- reading ---------------------------------------------------------------------------------------

ResultReader::ResultReader(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  file_ = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open " + path.string());
}

ResultReader::~ResultReader() {
  if (file_ >= 0) H5Fclose(file_);
}

std::string ResultReader::string_attribute(const std::string& name) const {
  Handle attribute(check(H5Aopen(file_, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
  Handle type(check(H5Aget_type(attribute), "get attribute type"), H5Tclose);
  const std::size_t size = H5Tget_size(type);
  std::string value(size, '\0');
  check_status(H5Aread(attribute, type, value.data()), "read attribute " + name);
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

double ResultReader::number_attribute(const std::string& name) const {
  Handle attribute(check(H5Aopen(file_, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
  double value = 0.0;
  check_status(H5Aread(attribute, H5T_NATIVE_DOUBLE, &value), "read attribute " + name);
  return value;
}

std::vector<std::string> ResultReader::series_names() const {
  Handle group(check(H5Gopen2(file_, "series", H5P_DEFAULT), "open /series"), H5Gclose);
  hsize_t count = 0;
  check_status(H5Gget_num_objs(group, &count), "count series");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < count; ++i) {
    const ssize_t length = H5Gget_objname_by_idx(group, i, nullptr, 0);
    std::string name(static_cast<std::size_t>(length), '\0');
    H5Gget_objname_by_idx(group, i, name.data(), static_cast<std::size_t>(length) + 1);
    names.push_back(name);
  }
  return names;
}

std::vector<double> ResultReader::dataset(const std::string& path, std::vector<std::size_t>* dims) const {
  Handle dataset(check(H5Dopen2(file_, path.c_str(), H5P_DEFAULT), "open " + path), H5Dclose);
  Handle space(check(H5Dget_space(dataset), "get space"), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> extent(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space, extent.data(), nullptr);
  std::size_t elements = 1;
  for (hsize_t e : extent) elements *= static_cast<std::size_t>(e);
  std::vector<double> values(elements);
  if (elements > 0)
    check_status(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
                 "read " + path);
  if (dims) dims->assign(extent.begin(), extent.end());
  return values;
}

std::vector<double> ResultReader::series(const std::string& name) const {
  return dataset("series/" + name);
}

std::string ResultReader::series_units(const std::string& name) const {
  Handle dataset(check(H5Dopen2(file_, ("series/" + name).c_str(), H5P_DEFAULT), "open series " + name),
                 H5Dclose);
  Handle attribute(check(H5Aopen(dataset, "units", H5P_DEFAULT), "open units"), H5Aclose);
  Handle type(check(H5Aget_type(attribute), "get units type"), H5Tclose);
  std::string value(H5Tget_size(type), '\0');
  check_status(H5Aread(attribute, type, value.data()), "read units");
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

std::size_t ResultReader::snapshot_count() const {
  Handle group(check(H5Gopen2(file_, "snapshots", H5P_DEFAULT), "open /snapshots"), H5Gclose);
  hsize_t count = 0;
  check_status(H5Gget_num_objs(group, &count), "count snapshots");
  return static_cast<std::size_t>(count);
}

}  // namespace grainflow::io
