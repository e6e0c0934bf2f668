// Ghost-layer filling; see boundary.hpp for the conventions.
#include "grainflow/solver/fluid/boundary.hpp"

#include <algorithm>

namespace grainflow::fluid {

Array3 make_cell_field(const Grid& g, double value) {
  return Array3(g.n[0], g.n[1], g.n[2], kGhost, value, g.collapsed);
}

FaceVector make_face_vector(const Grid& g) {
  FaceVector u;
  for (int c = 0; c < 3; ++c) {
    std::array<int, 3> m = g.n;
    m[static_cast<std::size_t>(c)] += 1;
    u.comp[static_cast<std::size_t>(c)] = Array3(m[0], m[1], m[2], kGhost, 0.0, g.collapsed);
  }
  return u;
}

namespace {

int wrap(int i, int n) {
  return ((i % n) + n) % n;
}

// Applies fn(idx) for every index of the padded extent in the two directions other than d, with idx[d]
// left for fn to set.
template <class Fn>
void for_plane(const Array3& f, int d, Fn fn) {
  const int g = f.ghost();
  const int a = (d + 1) % 3, b = (d + 2) % 3;
  const int na = f.n(a), nb = f.n(b);
  const bool ca = f.stride(a) == 0, cb = f.stride(b) == 0;  // collapsed: one entry
  for (int jb = cb ? 0 : -g; jb < (cb ? 1 : nb + g); ++jb) {
    std::array<int, 3> idx{0, 0, 0};
    idx[static_cast<std::size_t>(b)] = jb;
    for (int ja = ca ? 0 : -g; ja < (ca ? 1 : na + g); ++ja) {
      idx[static_cast<std::size_t>(a)] = ja;
      fn(idx);
    }
  }
}

// Cell-like layout along d (cells, or a face field of a component other than d). `tangent` is the
// wall-velocity component (NaN-free: only used when mirror_wall is true).
void fill_cell_like(Array3& f, int d, const Boundaries& bc, bool velocity, int comp) {
  const int n = f.n(d), g = f.ghost();
  const auto du = static_cast<std::size_t>(d);
  const FaceBc& lo = bc.at(d, 0);
  const FaceBc& hi = bc.at(d, 1);
  const double ulo = velocity ? lo.wall_velocity[static_cast<std::size_t>(comp)] : 0.0;
  const double uhi = velocity ? hi.wall_velocity[static_cast<std::size_t>(comp)] : 0.0;
  for_plane(f, d, [&](std::array<int, 3> idx) {
    auto get = [&](int i) {
      idx[du] = i;
      return f.at(idx);
    };
    auto set = [&](int i, double v) {
      idx[du] = i;
      f.at(idx) = v;
    };
    for (int m = 1; m <= g; ++m) {
      // low side: ghost -m mirrors interior m-1
      const int src_lo = std::min(m - 1, n - 1);
      const int src_hi = std::max(n - m, 0);
      double vlo, vhi;
      if (lo.kind == BcKind::kPeriodic) {
        vlo = get(wrap(-m, n));
        vhi = get(wrap(n - 1 + m, n));
      } else {
        vlo = (lo.kind == BcKind::kWall && velocity) ? 2.0 * ulo - get(src_lo) : get(0);
        vhi = (hi.kind == BcKind::kWall && velocity) ? 2.0 * uhi - get(src_hi) : get(n - 1);
      }
      if (lo.kind != BcKind::kNeighbour) set(-m, vlo);  // a neighbour's ghosts come from its halo
      if (hi.kind != BcKind::kNeighbour) set(n - 1 + m, vhi);
    }
  });
}

// Face layout along d for the normal component (faces 0..n).
void fill_face_normal(Array3& f, int d, const Boundaries& bc) {
  const int n = f.n(d) - 1, g = f.ghost();
  const auto du = static_cast<std::size_t>(d);
  const FaceBc& lo = bc.at(d, 0);
  const FaceBc& hi = bc.at(d, 1);
  for_plane(f, d, [&](std::array<int, 3> idx) {
    auto get = [&](int i) {
      idx[du] = i;
      return f.at(idx);
    };
    auto set = [&](int i, double v) {
      idx[du] = i;
      f.at(idx) = v;
    };
    if (lo.kind == BcKind::kPeriodic) {
      set(n, get(0));
      for (int m = 1; m <= g; ++m) {
        set(-m, get(wrap(-m, n)));
        set(n + m, get(wrap(m, n)));
      }
      return;
    }
    if (lo.kind == BcKind::kWall) set(0, 0.0);
    if (hi.kind == BcKind::kWall) set(n, 0.0);
    for (int m = 1; m <= g; ++m) {
      if (lo.kind != BcKind::kNeighbour) set(-m, lo.kind == BcKind::kWall ? -get(std::min(m, n)) : get(0));
      if (hi.kind != BcKind::kNeighbour)
        set(n + m, hi.kind == BcKind::kWall ? -get(std::max(n - m, 0)) : get(n));
    }
  });
}

}  // namespace

void fill_cell_ghosts(Array3& f, const Boundaries& bc) {
  for (int d = 0; d < 3; ++d)
    if (f.stride(d) != 0) fill_cell_like(f, d, bc, false, 0);
}

void fill_face_ghosts(Array3& f, int c, const Boundaries& bc) {
  for (int d = 0; d < 3; ++d) {
    if (f.stride(d) == 0) continue;  // collapsed periodic direction: nothing to fill
    if (d == c)
      fill_face_normal(f, d, bc);
    else
      fill_cell_like(f, d, bc, true, c);
  }
}

void fill_velocity_ghosts(FaceVector& u, const Boundaries& bc) {
  for (int c = 0; c < 3; ++c) fill_face_ghosts(u.comp[static_cast<std::size_t>(c)], c, bc);
}

bool face_is_unknown(int d, int i, int n, const Boundaries& bc) {
  if (bc.periodic(d)) return i < n;
  if (i == 0) return bc.at(d, 0).kind == BcKind::kOpen || bc.at(d, 0).kind == BcKind::kNeighbour;
  if (i == n) return bc.at(d, 1).kind == BcKind::kOpen || bc.at(d, 1).kind == BcKind::kNeighbour;
  return true;
}

}  // namespace grainflow::fluid
