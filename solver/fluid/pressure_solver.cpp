// MG-preconditioned CG for the variable-coefficient pressure equation; see pressure_solver.hpp.
#include "grainflow/solver/fluid/pressure_solver.hpp"

#include <cmath>
#include <stdexcept>

#include "grainflow/solver/fluid/parallel.hpp"

namespace grainflow::fluid {

namespace {

constexpr int kPreSweeps = 2;
constexpr int kCoarsestSweeps = 30;
constexpr int kCoarsestCells = 8;

inline int neighbour(const std::array<int, 3>& n, const std::array<bool, 3>& per, int i, int j, int k,
                     int face) {
  std::array<int, 3> q{i, j, k};
  const int d = face / 2;
  const int s = (face % 2) ? 1 : -1;
  const auto du = static_cast<std::size_t>(d);
  q[du] += s;
  if (q[du] < 0 || q[du] >= n[du]) {
    if (!per[du]) return -1;
    q[du] = (q[du] + n[du]) % n[du];
  }
  return q[0] + n[0] * (q[1] + n[1] * q[2]);
}

double dot(const std::vector<double>& a, const std::vector<double>& b, int nplane, int plane_size) {
  return deterministic_sum(
      nplane,
      [&](int k) {
        double s = 0.0;
        const std::size_t o = static_cast<std::size_t>(k) * static_cast<std::size_t>(plane_size);
        for (std::size_t m = o; m < o + static_cast<std::size_t>(plane_size); ++m) s += a[m] * b[m];
        return s;
      },
      static_cast<long>(nplane) * plane_size);
}

}  // namespace

void PressureSolver::build(std::array<int, 3> n, std::array<bool, 3> periodic,
                           const std::array<std::vector<double>, 6>& coeff, std::array<double, 3> h) {
  // Reuse the level storage of the previous build (same grid every step): no reallocation, no page faults.
  std::vector<Level> old = std::move(levels_);
  levels_.clear();
  Level L = old.empty() ? Level{} : std::move(old.front());
  L.n = n;
  L.periodic = periodic;
  L.h = h;
  const auto N = static_cast<std::size_t>(L.size());
  for (int f = 0; f < 6; ++f) {
    if (coeff[static_cast<std::size_t>(f)].size() != N) throw std::invalid_argument("PressureSolver: size");
    L.c[static_cast<std::size_t>(f)].assign(coeff[static_cast<std::size_t>(f)].begin(),
                                            coeff[static_cast<std::size_t>(f)].end());
  }
  L.diag.assign(N, 0.0);
  double dirichlet = 0.0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto m = static_cast<std::size_t>(i + n[0] * (j + n[1] * k));
        for (int f = 0; f < 6; ++f) {
          const double c = L.c[static_cast<std::size_t>(f)][m];
          L.diag[m] += c;
          if (neighbour(n, periodic, i, j, k, f) < 0) dirichlet += c;
        }
      }
  singular_ = !(dirichlet > 0.0);
  levels_.push_back(std::move(L));
  for (std::size_t l = 0;; ++l) {
    const Level& F = levels_[l];
    if (F.size() <= kCoarsestCells || (F.n[0] == 1 && F.n[1] == 1 && F.n[2] == 1)) break;
    coarsen(l, l + 1 < old.size() ? &old[l + 1] : nullptr);
  }
  for (auto& lev : levels_) {
    const auto M = static_cast<std::size_t>(lev.size());
    for (int f = 0; f < 6; ++f) lev.off[static_cast<std::size_t>(f)] = lev.c[static_cast<std::size_t>(f)];
    for (int k = 0; k < lev.n[2]; ++k)
      for (int j = 0; j < lev.n[1]; ++j)
        for (int i = 0; i < lev.n[0]; ++i)
          for (int f = 0; f < 6; ++f)
            if (neighbour(lev.n, lev.periodic, i, j, k, f) < 0 || lev.n[static_cast<std::size_t>(f / 2)] == 1)
              lev.off[static_cast<std::size_t>(f)]
                     [static_cast<std::size_t>(i + lev.n[0] * (j + lev.n[1] * k))] = 0.0;
    lev.x.assign(M, 0.0);
    lev.b.assign(M, 0.0);
    lev.r.assign(M, 0.0);
    lev.tmp.assign(M, 0.0);
  }
  r_.assign(N, 0.0);
  z_.assign(N, 0.0);
  p_.assign(N, 0.0);
  q_.assign(N, 0.0);
}

void PressureSolver::coarsen(std::size_t l, Level* reuse) {
  Level C = reuse ? std::move(*reuse) : Level{};
  {
    Level& F = levels_[l];
    for (int d = 0; d < 3; ++d) {
      const auto du = static_cast<std::size_t>(d);
      F.coarsened[du] = F.n[du] > 1;
      C.n[du] = F.coarsened[du] ? (F.n[du] + 1) / 2 : F.n[du];
      C.periodic[du] = F.periodic[du];
      C.h[du] = F.coarsened[du] ? 2.0 * F.h[du] : F.h[du];
    }
    const auto NC = static_cast<std::size_t>(C.size());
    for (auto& c : C.c) c.assign(NC, 0.0);
    C.diag.assign(NC, 0.0);
    F.to_coarse.assign(static_cast<std::size_t>(F.size()), 0);
    for (int k = 0; k < F.n[2]; ++k)
      for (int j = 0; j < F.n[1]; ++j)
        for (int i = 0; i < F.n[0]; ++i) {
          const int I = F.coarsened[0] ? i / 2 : i, J = F.coarsened[1] ? j / 2 : j,
                    K = F.coarsened[2] ? k / 2 : k;
          F.to_coarse[static_cast<std::size_t>(i + F.n[0] * (j + F.n[1] * k))] =
              I + C.n[0] * (J + C.n[1] * K);
        }
    for (int k = 0; k < F.n[2]; ++k)
      for (int j = 0; j < F.n[1]; ++j)
        for (int i = 0; i < F.n[0]; ++i) {
          const auto m = static_cast<std::size_t>(i + F.n[0] * (j + F.n[1] * k));
          const int mc = F.to_coarse[m];
          for (int f = 0; f < 6; ++f) {
            const double c = F.c[static_cast<std::size_t>(f)][m];
            if (c == 0.0) continue;
            const int nb = neighbour(F.n, F.periodic, i, j, k, f);
            if (nb >= 0 && F.to_coarse[static_cast<std::size_t>(nb)] == mc) continue;  // inside the aggregate
            const double s = F.coarsened[static_cast<std::size_t>(f / 2)] ? 0.5 : 1.0;
            C.c[static_cast<std::size_t>(f)][static_cast<std::size_t>(mc)] += s * c;
          }
        }
    for (std::size_t m = 0; m < NC; ++m)
      for (int f = 0; f < 6; ++f) C.diag[m] += C.c[static_cast<std::size_t>(f)][m];
  }
  levels_.push_back(std::move(C));
}

// Σ_nb off_nb x_nb for cell m = (i, j, k); neighbours wrap (a missing neighbour has off = 0).
#define GF_NEIGHBOUR_SUM(L, x, i, j, k, m)                                                                   \
  double nbsum = 0.0;                                                                                        \
  if (nx > 1) {                                                                                              \
    const std::size_t im = i > 0 ? m - 1 : m + nx - 1, ip = i < nx - 1 ? m + 1 : m + 1 - nx;                 \
    nbsum += L.off[0][m] * x[im] + L.off[1][m] * x[ip];                                                      \
  }                                                                                                          \
  if (ny > 1) {                                                                                              \
    const std::size_t sy = static_cast<std::size_t>(nx);                                                     \
    const std::size_t jm = j > 0 ? m - sy : m + sy * (ny - 1), jp = j < ny - 1 ? m + sy : m - sy * (ny - 1); \
    nbsum += L.off[2][m] * x[jm] + L.off[3][m] * x[jp];                                                      \
  }                                                                                                          \
  if (nz > 1) {                                                                                              \
    const std::size_t sz = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);                      \
    const std::size_t km = k > 0 ? m - sz : m + sz * (nz - 1), kp = k < nz - 1 ? m + sz : m - sz * (nz - 1); \
    nbsum += L.off[4][m] * x[km] + L.off[5][m] * x[kp];                                                      \
  }

void PressureSolver::apply(const Level& L, const std::vector<double>& x, std::vector<double>& y) const {
  const int nx = L.n[0], ny = L.n[1], nz = L.n[2];
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const auto m = static_cast<std::size_t>(i + nx * (j + ny * k));
        GF_NEIGHBOUR_SUM(L, x, i, j, k, m)
        y[m] = L.diag[m] * x[m] - nbsum;
      }
}

void PressureSolver::residual(const std::vector<double>& b, const std::vector<double>& x,
                              std::vector<double>& r) const {
  const Level& L = levels_.front();
  apply(L, x, r);
  for (std::size_t m = 0; m < r.size(); ++m) r[m] = b[m] - r[m];
}

void PressureSolver::smooth(Level& L, int colour_first, int sweeps) {
  const int nx = L.n[0], ny = L.n[1], nz = L.n[2];
  // Same-colour neighbours exist only across an odd periodic direction; only then update via a copy.
  bool inplace = true;
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    if (L.periodic[du] && L.n[du] > 1 && L.n[du] % 2 == 1) inplace = false;
  }
  std::vector<double>& out = inplace ? L.x : L.tmp;
  for (int s = 0; s < sweeps; ++s)
    for (int cc = 0; cc < 2; ++cc) {
      const int colour = (colour_first + cc) % 2;
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = (colour + j + k) % 2; i < nx; i += 2) {
            const auto m = static_cast<std::size_t>(i + nx * (j + ny * k));
            if (!(L.diag[m] > 0.0)) {
              out[m] = L.x[m];
              continue;
            }
            GF_NEIGHBOUR_SUM(L, L.x, i, j, k, m)
            out[m] = (L.b[m] + nbsum) / L.diag[m];
          }
      if (inplace) continue;
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = (colour + j + k) % 2; i < nx; i += 2) {
            const auto m = static_cast<std::size_t>(i + nx * (j + ny * k));
            L.x[m] = L.tmp[m];
          }
    }
}

#undef GF_NEIGHBOUR_SUM

void PressureSolver::vcycle(std::size_t l) {
  Level& L = levels_[l];
  std::fill(L.x.begin(), L.x.end(), 0.0);
  if (l + 1 == levels_.size()) {
    // Symmetric sweeps: red-black then black-red.
    for (int s = 0; s < kCoarsestSweeps; ++s) {
      smooth(L, 0, 1);
      smooth(L, 1, 1);
    }
    return;
  }
  smooth(L, 0, kPreSweeps);
  apply(L, L.x, L.r);
  for (std::size_t m = 0; m < L.r.size(); ++m) L.r[m] = L.b[m] - L.r[m];
  Level& C = levels_[l + 1];
  std::fill(C.b.begin(), C.b.end(), 0.0);
  for (std::size_t m = 0; m < L.r.size(); ++m) C.b[static_cast<std::size_t>(L.to_coarse[m])] += L.r[m];
  vcycle(l + 1);
  for (std::size_t m = 0; m < L.x.size(); ++m) L.x[m] += C.x[static_cast<std::size_t>(L.to_coarse[m])];
  // Post-smoothing in the reverse colour order keeps the preconditioner symmetric.
  for (int s = 0; s < kPreSweeps; ++s) {
    smooth(L, 1, 1);
  }
}

void PressureSolver::project_mean(std::vector<double>& v) const {
  const Level& L = levels_.front();
  const int plane = L.n[0] * L.n[1];
  const double s = deterministic_sum(
      L.n[2],
      [&](int k) {
        double a = 0.0;
        const std::size_t o = static_cast<std::size_t>(k) * static_cast<std::size_t>(plane);
        for (std::size_t m = o; m < o + static_cast<std::size_t>(plane); ++m) a += v[m];
        return a;
      },
      static_cast<long>(v.size()));
  const double mean = s / static_cast<double>(v.size());
  for (double& a : v) a -= mean;
}

PressureSolveStats PressureSolver::solve(const std::vector<double>& b_in, std::vector<double>& x,
                                         double rel_tol, int max_iter) {
  PressureSolveStats st;
  Level& F = levels_.front();
  const int plane = F.n[0] * F.n[1], nplane = F.n[2];
  std::vector<double> b = b_in;
  if (singular_) project_mean(b);
  const double bnorm = std::sqrt(dot(b, b, nplane, plane));
  if (x.size() != b.size()) x.assign(b.size(), 0.0);
  if (bnorm == 0.0) {
    std::fill(x.begin(), x.end(), 0.0);
    st.converged = true;
    return st;
  }
  residual(b, x, r_);
  if (singular_) project_mean(r_);
  double rnorm = std::sqrt(dot(r_, r_, nplane, plane));
  double rz_old = 0.0;
  for (int it = 0; it < max_iter; ++it) {
    st.relative_residual = rnorm / bnorm;
    if (st.relative_residual <= rel_tol) {
      st.converged = true;
      break;
    }
    F.b = r_;
    vcycle(0);
    z_ = F.x;
    if (singular_) project_mean(z_);
    const double rz = dot(r_, z_, nplane, plane);
    if (it == 0) {
      p_ = z_;
    } else {
      const double beta = rz / rz_old;
      for (std::size_t m = 0; m < p_.size(); ++m) p_[m] = z_[m] + beta * p_[m];
    }
    rz_old = rz;
    apply(F, p_, q_);
    const double pq = dot(p_, q_, nplane, plane);
    if (!(pq > 0.0)) break;
    const double alpha = rz / pq;
    for (std::size_t m = 0; m < x.size(); ++m) {
      x[m] += alpha * p_[m];
      r_[m] -= alpha * q_[m];
    }
    if (singular_) project_mean(r_);
    rnorm = std::sqrt(dot(r_, r_, nplane, plane));
    st.iterations = it + 1;
  }
  st.relative_residual = rnorm / bnorm;
  st.converged = st.converged || st.relative_residual <= rel_tol;
  if (singular_) project_mean(x);
  return st;
}

}  // namespace grainflow::fluid
