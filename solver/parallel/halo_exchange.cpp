// Halo exchange of padded cell and face fields between the boxes of a CartesianDecomposition; see
// halo_exchange.hpp.
#include "grainflow/solver/parallel/halo_exchange.hpp"

#include <stdexcept>
#include <string>

namespace grainflow::parallel {

namespace {

// Tags: the message towards the high neighbour and the one towards the low one, per direction.
int tag(int d, int towards_high) {
  return 100 + 2 * d + towards_high;
}

// Index range [lo, hi) per direction.
struct Range {
  std::array<int, 3> lo{}, hi{};
  std::size_t count() const {
    std::size_t c = 1;
    for (int d = 0; d < 3; ++d)
      c *= static_cast<std::size_t>(hi[static_cast<std::size_t>(d)] - lo[static_cast<std::size_t>(d)]);
    return c;
  }
};

// The whole padded range of `a`, with direction d replaced by [lo, hi).
Range slab(const fluid::Array3& a, int d, int lo, int hi) {
  Range r;
  for (int e = 0; e < 3; ++e) {
    const auto eu = static_cast<std::size_t>(e);
    const int g = a.stride(e) == 0 ? 0 : a.ghost();  // a collapsed direction: its one stored entry
    r.lo[eu] = -g;
    r.hi[eu] = (a.stride(e) == 0 ? 1 : a.n(e)) + g;
  }
  r.lo[static_cast<std::size_t>(d)] = lo;
  r.hi[static_cast<std::size_t>(d)] = hi;
  return r;
}

void pack(const fluid::Array3& a, const Range& r, std::vector<double>& buf) {
  buf.resize(r.count());
  std::size_t p = 0;
  for (int k = r.lo[2]; k < r.hi[2]; ++k)
    for (int j = r.lo[1]; j < r.hi[1]; ++j)
      for (int i = r.lo[0]; i < r.hi[0]; ++i) buf[p++] = a(i, j, k);
}

void unpack(fluid::Array3& a, const Range& r, const std::vector<double>& buf) {
  std::size_t p = 0;
  for (int k = r.lo[2]; k < r.hi[2]; ++k)
    for (int j = r.lo[1]; j < r.hi[1]; ++j)
      for (int i = r.lo[0]; i < r.hi[0]; ++i) a(i, j, k) = buf[p++];
}

}  // namespace

HaloExchange::HaloExchange(const CartesianDecomposition& dec, int layers) : dec_(dec), layers_(layers) {
  if (layers < 1) throw std::invalid_argument("HaloExchange: layers must be >= 1");
}

void HaloExchange::exchange_cells(fluid::Array3& field) {
  exchange(field, {0, 0, 0});
}

void HaloExchange::exchange_faces(fluid::Array3& field, int component) {
  if (component < 0 || component > 2)
    throw std::invalid_argument("HaloExchange: component must be 0, 1 or 2");
  std::array<int, 3> extra{0, 0, 0};
  extra[static_cast<std::size_t>(component)] = 1;
  exchange(field, extra);
}

void HaloExchange::exchange_faces(fluid::FaceVector& u) {
  for (int c = 0; c < 3; ++c) exchange_faces(u.comp[static_cast<std::size_t>(c)], c);
}

void HaloExchange::exchange(fluid::Array3& field, std::array<int, 3> extra) {
  check(field, extra);
  for (int d = 0; d < 2; ++d) exchange_direction(field, d, extra[static_cast<std::size_t>(d)]);
}

void HaloExchange::check(const fluid::Array3& field, std::array<int, 3> extra) const {
  const std::array<int, 3> n = dec_.local_cells();
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    const bool collapsed = field.stride(d) == 0;
    if (field.n(d) != n[du] + extra[du] && !(collapsed && n[du] == 1))
      throw std::invalid_argument("HaloExchange: field has " + std::to_string(field.n(d)) +
                                  " entries along direction " + std::to_string(d) + ", the box needs " +
                                  std::to_string(n[du] + extra[du]));
  }
  // Checked the same way on every rank (from the decomposition, not the local box), so that all ranks throw
  // together instead of some waiting in an exchange.
  if (field.ghost() < layers_)
    throw std::invalid_argument("HaloExchange: the field has " + std::to_string(field.ghost()) +
                                " ghost layers, " + std::to_string(layers_) + " are exchanged");
  const RankGrid p = dec_.rank_grid();
  const std::array<int, 2> ranks_along{p.px, p.py};
  for (int d = 0; d < 2; ++d) {
    const auto du = static_cast<std::size_t>(d);
    const int narrowest = dec_.global_cells()[du] / ranks_along[du];  // rank_grid.hpp: sizes ⌊N/p⌋ or ⌈N/p⌉
    if (field.stride(d) != 0 && narrowest < layers_)
      throw std::invalid_argument("HaloExchange: a box " + std::to_string(narrowest) +
                                  " cells wide along direction " + std::to_string(d) + " cannot fill " +
                                  std::to_string(layers_) + " ghost layers from its own cells");
  }
}

void HaloExchange::accumulate_cells(fluid::Array3& field) {
  check(field, {0, 0, 0});
  accumulate_direction(field, 1);
  accumulate_direction(field, 0);
}

void HaloExchange::accumulate_direction(fluid::Array3& a, int d) {
  if (a.stride(d) == 0) return;
  const int lo_nb = dec_.neighbour(d, 0), hi_nb = dec_.neighbour(d, 1);
  if (lo_nb == MPI_PROC_NULL && hi_nb == MPI_PROC_NULL) return;
  const int L = layers_, nc = a.n(d);
  MPI_Comm comm = dec_.comm();
  // The slabs: z over the box's cells; along y (the first pass) x over the padded range, along x (the
  // second) y over the box's cells only, whose ghosts the first pass has already passed on.
  auto range = [&](int lo, int hi) {
    Range r = slab(a, d, lo, hi);
    r.lo[2] = 0;
    r.hi[2] = a.stride(2) == 0 ? 1 : a.n(2);
    if (d == 0 && a.stride(1) != 0) {
      r.lo[1] = 0;
      r.hi[1] = a.n(1);
    }
    return r;
  };
  auto add = [&](const Range& r, const std::vector<double>& buf) {
    std::size_t p = 0;
    for (int k = r.lo[2]; k < r.hi[2]; ++k)
      for (int j = r.lo[1]; j < r.hi[1]; ++j)
        for (int i = r.lo[0]; i < r.hi[0]; ++i) a(i, j, k) += buf[p++];
  };
  auto clear = [&](const Range& r) {
    for (int k = r.lo[2]; k < r.hi[2]; ++k)
      for (int j = r.lo[1]; j < r.hi[1]; ++j)
        for (int i = r.lo[0]; i < r.hi[0]; ++i) a(i, j, k) = 0.0;
  };
  // Both messages are packed before either is added: with one rank along a periodic d the box is its own
  // neighbour on both sides, and its high ghosts must not pick up what its low ghosts brought.
  const Range high_ghosts = range(nc, nc + L), low_ghosts = range(-L, 0);
  const Range first = range(0, L), last = range(nc - L, nc);
  std::vector<double> up, down;
  pack(a, high_ghosts, up);   // to the high neighbour's first L cells
  pack(a, low_ghosts, down);  // to the low neighbour's last L cells
  if (hi_nb != MPI_PROC_NULL) clear(high_ghosts);
  if (lo_nb != MPI_PROC_NULL) clear(low_ghosts);
  std::vector<double> from_low(first.count()), from_high(last.count());
  MPI_Sendrecv(up.data(), static_cast<int>(up.size()), MPI_DOUBLE, hi_nb, tag(d, 1) + 10, from_low.data(),
               static_cast<int>(from_low.size()), MPI_DOUBLE, lo_nb, tag(d, 1) + 10, comm, MPI_STATUS_IGNORE);
  MPI_Sendrecv(down.data(), static_cast<int>(down.size()), MPI_DOUBLE, lo_nb, tag(d, 0) + 10,
               from_high.data(), static_cast<int>(from_high.size()), MPI_DOUBLE, hi_nb, tag(d, 0) + 10, comm,
               MPI_STATUS_IGNORE);
  if (lo_nb != MPI_PROC_NULL) add(first, from_low);
  if (hi_nb != MPI_PROC_NULL) add(last, from_high);
}

void HaloExchange::exchange_direction(fluid::Array3& a, int d, int extra) {
  if (a.stride(d) == 0) return;  // stored once: nothing to exchange
  const int lo_nb = dec_.neighbour(d, 0), hi_nb = dec_.neighbour(d, 1);
  if (lo_nb == MPI_PROC_NULL && hi_nb == MPI_PROC_NULL) return;
  const int L = layers_, nc = a.n(d) - extra;  // cells of the box along d
  MPI_Comm comm = dec_.comm();
  // Towards the high neighbour: my last L cells fill its low ghosts; I receive my low ghosts from below.
  {
    const Range out = slab(a, d, nc - L, nc), in = slab(a, d, -L, 0);
    pack(a, out, send_);
    recv_.resize(in.count());
    MPI_Sendrecv(send_.data(), static_cast<int>(send_.size()), MPI_DOUBLE, hi_nb, tag(d, 1), recv_.data(),
                 static_cast<int>(recv_.size()), MPI_DOUBLE, lo_nb, tag(d, 1), comm, MPI_STATUS_IGNORE);
    if (lo_nb != MPI_PROC_NULL) unpack(a, in, recv_);
  }
  // Towards the low neighbour: my first L + extra entries (the shared face first, for a face field) fill its
  // high side; I receive mine from above.
  {
    const Range out = slab(a, d, 0, L + extra), in = slab(a, d, nc, nc + extra + L);
    pack(a, out, send_);
    recv_.resize(in.count());
    MPI_Sendrecv(send_.data(), static_cast<int>(send_.size()), MPI_DOUBLE, lo_nb, tag(d, 0), recv_.data(),
                 static_cast<int>(recv_.size()), MPI_DOUBLE, hi_nb, tag(d, 0), comm, MPI_STATUS_IGNORE);
    if (hi_nb != MPI_PROC_NULL) unpack(a, in, recv_);
  }
}

}  // namespace grainflow::parallel
