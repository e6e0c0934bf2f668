// Whole-grid fluid fields and states to and from the boxes; see fluid_transfer.hpp.
#include "grainflow/solver/parallel/fluid_transfer.hpp"

#include <mpi.h>

#include <stdexcept>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/fluid_state.hpp"

namespace grainflow::parallel {

namespace {

std::array<int, 3> interior(const fluid::Array3& a) {
  return {a.nx(), a.ny(), a.nz()};
}

std::size_t volume(const std::array<int, 3>& n) {
  return static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(n[2]);
}

}  // namespace

FluidTransfer::FluidTransfer(const CartesianDecomposition& dec, int root) : dec_(dec), root_(root) {
  const int R = dec.ranks();
  if (root < 0 || root >= R)
    throw std::invalid_argument("FluidTransfer: root is not a rank of the decomposition");
  std::array<int, 6> mine{dec.lo()[0], dec.lo()[1], dec.lo()[2]};
  const std::array<int, 3> n = dec.local_cells();
  for (int d = 0; d < 3; ++d) mine[static_cast<std::size_t>(3 + d)] = n[static_cast<std::size_t>(d)];
  std::vector<int> all(static_cast<std::size_t>(6 * R));
  MPI_Allgather(mine.data(), 6, MPI_INT, all.data(), 6, MPI_INT, dec.comm());
  lo_.resize(static_cast<std::size_t>(R));
  cells_.resize(static_cast<std::size_t>(R));
  for (std::size_t r = 0; r < static_cast<std::size_t>(R); ++r)
    for (std::size_t d = 0; d < 3; ++d) {
      lo_[r][d] = all[6 * r + d];
      cells_[r][d] = all[6 * r + 3 + d];
    }
  counts_.resize(static_cast<std::size_t>(R));
  displs_.resize(static_cast<std::size_t>(R));
}

std::array<int, 3> FluidTransfer::extent(int r, const fluid::Array3& local_like) const {
  const std::array<int, 3> mine = dec_.local_cells(), n = interior(local_like);
  std::array<int, 3> e{};
  for (std::size_t d = 0; d < 3; ++d) e[d] = cells_[static_cast<std::size_t>(r)][d] + (n[d] - mine[d]);
  return e;
}

void FluidTransfer::gather(const fluid::Array3& local, fluid::Array3* global) {
  const int R = dec_.ranks();
  const std::array<int, 3> n = interior(local);
  send_.clear();
  send_.reserve(volume(n));
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) send_.push_back(local(i, j, k));
  int total = 0;
  for (int r = 0; r < R; ++r) {
    counts_[static_cast<std::size_t>(r)] = static_cast<int>(volume(extent(r, local)));
    displs_[static_cast<std::size_t>(r)] = total;
    total += counts_[static_cast<std::size_t>(r)];
  }
  if (is_root()) recv_.resize(static_cast<std::size_t>(total));
  MPI_Gatherv(send_.data(), static_cast<int>(send_.size()), MPI_DOUBLE, recv_.data(), counts_.data(),
              displs_.data(), MPI_DOUBLE, root_, dec_.comm());
  if (!is_root()) return;
  if (!global) throw std::invalid_argument("FluidTransfer::gather: the root needs the whole-grid field");
  for (int r = 0; r < R; ++r) {
    const std::array<int, 3> e = extent(r, local), lo = lo_[static_cast<std::size_t>(r)];
    std::size_t p = static_cast<std::size_t>(displs_[static_cast<std::size_t>(r)]);
    for (int k = 0; k < e[2]; ++k)
      for (int j = 0; j < e[1]; ++j)
        for (int i = 0; i < e[0]; ++i) (*global)(lo[0] + i, lo[1] + j, lo[2] + k) = recv_[p++];
  }
}

void FluidTransfer::scatter(const fluid::Array3* global, fluid::Array3& local) {
  const int R = dec_.ranks();
  int total = 0;
  for (int r = 0; r < R; ++r) {
    counts_[static_cast<std::size_t>(r)] = static_cast<int>(volume(extent(r, local)));
    displs_[static_cast<std::size_t>(r)] = total;
    total += counts_[static_cast<std::size_t>(r)];
  }
  if (is_root()) {
    if (!global) throw std::invalid_argument("FluidTransfer::scatter: the root needs the whole-grid field");
    send_.clear();
    send_.reserve(static_cast<std::size_t>(total));
    for (int r = 0; r < R; ++r) {
      const std::array<int, 3> e = extent(r, local), lo = lo_[static_cast<std::size_t>(r)];
      for (int k = 0; k < e[2]; ++k)
        for (int j = 0; j < e[1]; ++j)
          for (int i = 0; i < e[0]; ++i) send_.push_back((*global)(lo[0] + i, lo[1] + j, lo[2] + k));
    }
  }
  const std::array<int, 3> n = interior(local);
  recv_.resize(volume(n));
  MPI_Scatterv(send_.data(), counts_.data(), displs_.data(), MPI_DOUBLE, recv_.data(),
               static_cast<int>(recv_.size()), MPI_DOUBLE, root_, dec_.comm());
  std::size_t p = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) local(i, j, k) = recv_[p++];
}

namespace {

// The state's fields as arrays of a solver's layout (every state vector is a padded Array3's storage).
struct StateArrays {
  fluid::Array3 af, af_next, alpha1, p, K;
  std::array<fluid::Array3, 3> S;
  fluid::FaceVector u, phi;

  explicit StateArrays(const fluid::FluidSolver& solver) {
    const fluid::Grid& g = solver.grid();
    for (fluid::Array3* a : {&af, &af_next, &alpha1, &p, &K, &S[0], &S[1], &S[2]})
      *a = fluid::make_cell_field(g);
    u = fluid::make_face_vector(g);
    phi = u;
  }
  void load(const fluid::FluidState& s) {
    af.raw() = s.alpha_f;
    af_next.raw() = s.alpha_f_next;
    alpha1.raw() = s.alpha1;
    p.raw() = s.pressure;
    K.raw() = s.K;
    for (std::size_t d = 0; d < 3; ++d) {
      S[d].raw() = s.S[d];
      u.comp[d].raw() = s.u[d];
      phi.comp[d].raw() = s.phi[d];
    }
  }
  void store(fluid::FluidState& s) const {
    s.alpha_f = af.raw();
    s.alpha_f_next = af_next.raw();
    s.alpha1 = alpha1.raw();
    s.pressure = p.raw();
    s.K = K.raw();
    for (std::size_t d = 0; d < 3; ++d) {
      s.S[d] = S[d].raw();
      s.u[d] = u.comp[d].raw();
      s.phi[d] = phi.comp[d].raw();
    }
  }
  template <class F>
  void each(StateArrays* other, F f) {
    f(af, other ? &other->af : nullptr);
    f(af_next, other ? &other->af_next : nullptr);
    f(alpha1, other ? &other->alpha1 : nullptr);
    f(p, other ? &other->p : nullptr);
    f(K, other ? &other->K : nullptr);
    for (std::size_t d = 0; d < 3; ++d) {
      f(S[d], other ? &other->S[d] : nullptr);
      f(u.comp[d], other ? &other->u.comp[d] : nullptr);
      f(phi.comp[d], other ? &other->phi.comp[d] : nullptr);
    }
  }
};

}  // namespace

void FluidTransfer::gather(const fluid::FluidSolver& box, fluid::FluidSolver* whole) {
  if (is_root() && !whole)
    throw std::invalid_argument("FluidTransfer::gather: the root needs the whole solver");
  const fluid::FluidState mine = box.capture_state();
  StateArrays local(box);
  local.load(mine);
  if (!is_root()) {
    local.each(nullptr, [&](fluid::Array3& l, fluid::Array3*) { gather(l, nullptr); });
    return;
  }
  fluid::FluidState all = whole->capture_state();
  StateArrays global(*whole);
  global.load(all);
  local.each(&global, [&](fluid::Array3& l, fluid::Array3* g) { gather(l, g); });
  global.store(all);
  all.time = mine.time;
  all.dt_old = mine.dt_old;
  all.steps = mine.steps;
  whole->restore_state(all);
  whole->fill_state_ghosts();
}

void FluidTransfer::scatter(const fluid::FluidSolver* whole, fluid::FluidSolver& box) {
  if (is_root() && !whole)
    throw std::invalid_argument("FluidTransfer::scatter: the root needs the whole solver");
  fluid::FluidState mine = box.capture_state();
  StateArrays local(box);
  std::array<double, 3> clock{0.0, 0.0, 0.0};
  if (is_root()) {
    const fluid::FluidState all = whole->capture_state();
    StateArrays global(*whole);
    global.load(all);
    local.each(&global, [&](fluid::Array3& l, fluid::Array3* g) { scatter(g, l); });
    clock = {all.time, all.dt_old, static_cast<double>(all.steps)};
  } else {
    local.each(nullptr, [&](fluid::Array3& l, fluid::Array3*) { scatter(nullptr, l); });
  }
  MPI_Bcast(clock.data(), 3, MPI_DOUBLE, root_, dec_.comm());
  local.store(mine);
  mine.time = clock[0];
  mine.dt_old = clock[1];
  mine.steps = static_cast<std::int64_t>(clock[2]);
  box.restore_state(mine);
  box.fill_state_ghosts();
}

}  // namespace grainflow::parallel
