#pragma once
// Padded 3-D arrays for the fluid solver: cell fields and staggered (MAC) face fields.
//
// An Array3 holds nx × ny × nz interior entries plus `ghost` layers on every side, indexed (i, j, k) with
// i in [-ghost, nx + ghost). Cell fields have the grid's cell counts; the face field of velocity component d
// has n_d + 1 entries along d (face i sits between cells i − 1 and i). Storage is x-fastest.
#include <array>
#include <cstddef>
#include <vector>

namespace grainflow::fluid {

using Vec3 = std::array<double, 3>;

class Array3 {
 public:
  Array3() = default;
  // `collapse[d]`: direction d is one periodic cell (the quasi-2-D slab): it is stored once, with stride 0,
  // so every index along d (ghosts included) reads the same entry.
  Array3(int nx, int ny, int nz, int ghost, double value = 0.0,
         std::array<bool, 3> collapse = {false, false, false})
      : n_{nx, ny, nz}, g_(ghost) {
    std::array<std::size_t, 3> ext{};
    for (std::size_t d = 0; d < 3; ++d) {
      go_[d] = collapse[d] ? 0 : ghost;
      ext[d] = collapse[d] ? 1 : static_cast<std::size_t>(n_[d] + 2 * ghost);
    }
    st_[0] = collapse[0] ? 0 : 1;
    st_[1] = collapse[1] ? 0 : static_cast<std::ptrdiff_t>(ext[0]);
    st_[2] = collapse[2] ? 0 : static_cast<std::ptrdiff_t>(ext[0] * ext[1]);
    data_.assign(ext[0] * ext[1] * ext[2], value);
  }

  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>((i + go_[0]) * st_[0] + (j + go_[1]) * st_[1] + (k + go_[2]) * st_[2]);
  }
  double& operator()(int i, int j, int k) { return data_[index(i, j, k)]; }
  double operator()(int i, int j, int k) const { return data_[index(i, j, k)]; }
  double at(std::array<int, 3> ijk) const { return (*this)(ijk[0], ijk[1], ijk[2]); }
  double& at(std::array<int, 3> ijk) { return (*this)(ijk[0], ijk[1], ijk[2]); }

  int n(int d) const { return n_[static_cast<std::size_t>(d)]; }
  int nx() const { return n_[0]; }
  int ny() const { return n_[1]; }
  int nz() const { return n_[2]; }
  int ghost() const { return g_; }
  // Index offset between neighbours along d (0 for a collapsed direction).
  std::ptrdiff_t stride(int d) const { return st_[static_cast<std::size_t>(d)]; }
  double* data() { return data_.data(); }
  const double* data() const { return data_.data(); }
  void fill(double v) { data_.assign(data_.size(), v); }
  std::vector<double>& raw() { return data_; }
  const std::vector<double>& raw() const { return data_; }
  bool empty() const { return data_.empty(); }

 private:
  std::array<int, 3> n_{0, 0, 0};
  int g_ = 0;
  std::array<std::ptrdiff_t, 3> go_{0, 0, 0};
  std::array<std::ptrdiff_t, 3> st_{0, 0, 0};
  std::vector<double> data_;
};

// Velocity on the MAC grid: comp[d] lives on the faces normal to d.
struct FaceVector {
  std::array<Array3, 3> comp;
};

}  // namespace grainflow::fluid
