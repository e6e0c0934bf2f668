// Bounded VOF transport (MULES-type FCT); see vof.hpp.
#include "grainflow/solver/fluid/vof.hpp"

#include <algorithm>
#include <cmath>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/decomposition.hpp"
#include "grainflow/solver/fluid/momentum.hpp"
#include "grainflow/solver/fluid/parallel.hpp"

namespace grainflow::fluid {

namespace {
using I3 = std::array<int, 3>;
inline I3 sh(I3 p, int d, int s) {
  p[static_cast<std::size_t>(d)] += s;
  return p;
}
constexpr int kLimiterIterations = 3;

// Visits every face of direction d that can carry flux (interior, open, periodic faces 0..n-1).
template <class Fn>
void for_flux_faces(const Grid& g, const Boundaries& bc, int d, Fn fn) {
  for_unknown_faces(g, bc, d, fn);
}
}  // namespace

double face_normal(const Grid& g, const Array3& a, int d, I3 P) {
  const I3 L = sh(P, d, -1);
  double gr[3];
  for (int e = 0; e < 3; ++e) {
    const double he = g.h[static_cast<std::size_t>(e)];
    if (e == d) {
      gr[e] = (a.at(P) - a.at(L)) / he;
    } else if (g.n[static_cast<std::size_t>(e)] == 1) {
      gr[e] = 0.0;
    } else {
      gr[e] = 0.25 * (a.at(sh(P, e, 1)) - a.at(sh(P, e, -1)) + a.at(sh(L, e, 1)) - a.at(sh(L, e, -1))) / he;
    }
  }
  const double hmean = std::cbrt(g.h[0] * g.h[1] * g.h[2]);
  const double mag = std::sqrt(gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]);
  return gr[d] / (mag + 1e-8 / hmean);  // δ_N = 1e-8 / h (as OpenFOAM's deltaN)
}

VofStats advance_vof(const Grid& g, const Boundaries& bc, const FaceVector& phi, const Array3& af_old,
                     const Array3& af_new, double dt, double c_alpha, int max_subcycles, Array3& alpha1,
                     VofWorkspace& ws) {
  SerialDecomposition dec(g, bc);
  return advance_vof(dec, phi, af_old, af_new, dt, c_alpha, max_subcycles, alpha1, ws);
}

VofStats advance_vof(FluidDecomposition& dec, const FaceVector& phi, const Array3& af_old,
                     const Array3& af_new, double dt, double c_alpha, int max_subcycles, Array3& alpha1,
                     VofWorkspace& ws) {
  const Grid& g = dec.grid();
  const Boundaries& bc = dec.boundaries();
  VofStats st;
  if (ws.Q.empty()) {
    for (Array3* f :
         {&ws.outflow, &ws.Q, &ws.QL, &ws.af0, &ws.af1, &ws.amax, &ws.amin, &ws.Rp, &ws.Rm, &ws.aL})
      *f = make_cell_field(g);
    ws.FL = ws.A = ws.lim = make_face_vector(g);
  }
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const double V = g.cell_volume();
  // Outflow Courant with the smaller of the two void fractions.
  Array3& outflow = ws.outflow;
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double o = 0.0;
        for (int d = 0; d < 3; ++d) {
          const Array3& f = phi.comp[static_cast<std::size_t>(d)];
          const I3 P{i, j, k};
          o += std::max(0.0, f.at(sh(P, d, 1))) + std::max(0.0, -f.at(P));
        }
        outflow(i, j, k) = o;
      }
  const double co = dec.max(deterministic_max(
      nz,
      [&](int k) {
        double m = 0.0;
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i)
            m = std::max(m, outflow(i, j, k) * dt / (V * std::min(af_old(i, j, k), af_new(i, j, k))));
        return m;
      },
      0.0, g.cells()));
  st.outflow_courant = co;
  const int nsub = std::clamp(static_cast<int>(std::ceil(co / 0.95)), 1, max_subcycles);
  st.subcycles = nsub;
  const double ds = dt / nsub;

  Array3 &Q = ws.Q, &QL = ws.QL, &af0 = ws.af0, &af1 = ws.af1, &amax = ws.amax, &amin = ws.amin, &Rp = ws.Rp,
         &Rm = ws.Rm, &aL = ws.aL;
  FaceVector &FL = ws.FL, &A = ws.A;
  double gmin = 1.0, gmax = 0.0;

  for (int s = 0; s < nsub; ++s) {
    const double w0 = static_cast<double>(s) / nsub, w1 = static_cast<double>(s + 1) / nsub;
    fill_cell_ghosts(alpha1, dec);
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          af0(i, j, k) = (1 - w0) * af_old(i, j, k) + w0 * af_new(i, j, k);
          af1(i, j, k) = (1 - w1) * af_old(i, j, k) + w1 * af_new(i, j, k);
          Q(i, j, k) = af0(i, j, k) * alpha1(i, j, k);
        }
    // Low-order and antidiffusive fluxes.
    for (int d = 0; d < 3; ++d) {
      const Array3& f = phi.comp[static_cast<std::size_t>(d)];
      Array3& fl = FL.comp[static_cast<std::size_t>(d)];
      Array3& ad = A.comp[static_cast<std::size_t>(d)];
      const int n = g.n[static_cast<std::size_t>(d)];
      for_flux_faces(g, bc, d, [&](int i, int j, int k) {
        const I3 P{i, j, k};
        const int id = P[static_cast<std::size_t>(d)];
        const double F = f.at(P);
        const bool open_lo = id == 0 && bc.at(d, 0).kind == BcKind::kOpen,
                   open_hi = id == n && bc.at(d, 1).kind == BcKind::kOpen;
        const I3 L = sh(P, d, -1);
        if (open_lo || open_hi) {
          const double a_in = 0.0;  // air enters through an open face
          const double a_cell = open_lo ? alpha1.at(P) : alpha1.at(L);
          const bool outflow_face = open_lo ? F < 0 : F > 0;
          fl.at(P) = F * (outflow_face ? a_cell : a_in);
          ad.at(P) = 0.0;
          return;
        }
        const double aLL = alpha1.at(sh(P, d, -2)), aLc = alpha1.at(L), aR = alpha1.at(P),
                     aRR = alpha1.at(sh(P, d, 1));
        const double low = F >= 0 ? aLc : aR;
        const double high = F >= 0 ? tvd_face(aLL, aLc, aR) : tvd_face(aRR, aR, aLc);
        const double Fr = c_alpha * std::abs(F) * face_normal(g, alpha1, d, P);
        const double donor = Fr >= 0 ? aLc : aR, acceptor = Fr >= 0 ? aR : aLc;
        const double comp = Fr * std::clamp(donor, 0.0, 1.0) * (1.0 - std::clamp(acceptor, 0.0, 1.0));
        fl.at(P) = F * low;
        ad.at(P) = F * high + comp - F * low;
      });
      if (bc.periodic(d)) {
        fill_face_ghosts(fl, d, bc);
        fill_face_ghosts(ad, d, bc);
      }
    }
    // Low-order solution and local bounds.
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const I3 P{i, j, k};
          double net = 0.0, netphi = 0.0;
          for (int d = 0; d < 3; ++d) {
            net += FL.comp[static_cast<std::size_t>(d)].at(sh(P, d, 1)) -
                   FL.comp[static_cast<std::size_t>(d)].at(P);
            netphi += phi.comp[static_cast<std::size_t>(d)].at(sh(P, d, 1)) -
                      phi.comp[static_cast<std::size_t>(d)].at(P);
          }
          QL.at(P) = Q.at(P) - ds / V * net;
          // α_f implied by the fluxes (equals af1 to the pressure-solver tolerance).
          const double af_star = af0.at(P) - ds / V * netphi;
          aL.at(P) = QL.at(P) / std::max(af_star, 1e-12);
        }
    fill_cell_ghosts(aL, dec);
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const I3 P{i, j, k};
          double lo = std::min(alpha1.at(P), aL.at(P)), hi = std::max(alpha1.at(P), aL.at(P));
          for (int d = 0; d < 3; ++d) {
            if (g.n[static_cast<std::size_t>(d)] == 1) continue;
            for (int sgn = -1; sgn <= 1; sgn += 2) {
              const I3 N = sh(P, d, sgn);
              const int id = N[static_cast<std::size_t>(d)];
              // A neighbour outside the box counts only across a periodic side or another box (the side's
              // kind looked up only there: in the inner cells' hot loop the test is the index alone).
              if (id < 0 || id >= g.n[static_cast<std::size_t>(d)]) {
                const BcKind side = bc.at(d, id < 0 ? 0 : 1).kind;
                if (side != BcKind::kPeriodic && side != BcKind::kNeighbour) continue;
              }
              lo = std::min({lo, alpha1.at(N), aL.at(N)});
              hi = std::max({hi, alpha1.at(N), aL.at(N)});
            }
          }
          double netphi = 0.0;
          for (int d = 0; d < 3; ++d)
            netphi += phi.comp[static_cast<std::size_t>(d)].at(sh(P, d, 1)) -
                      phi.comp[static_cast<std::size_t>(d)].at(P);
          const double af_star = af0.at(P) - ds / V * netphi;
          amin.at(P) = std::max(0.0, lo) * af_star;
          amax.at(P) = std::min(1.0, hi) * af_star;
        }
    // Iterated Zalesak limiter on the remaining antidiffusive flux.
    for (int it = 0; it < kLimiterIterations; ++it) {
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i) {
            const I3 P{i, j, k};
            double pin = 0.0, pout = 0.0;
            for (int d = 0; d < 3; ++d) {
              const Array3& ad = A.comp[static_cast<std::size_t>(d)];
              const double hi = ad.at(sh(P, d, 1)), lo = ad.at(P);  // +: flux in +d
              pin += std::max(0.0, -hi) + std::max(0.0, lo);
              pout += std::max(0.0, hi) + std::max(0.0, -lo);
            }
            pin *= ds / V;
            pout *= ds / V;
            const double qp = std::max(0.0, amax.at(P) - QL.at(P)), qm = std::max(0.0, QL.at(P) - amin.at(P));
            Rp.at(P) = pin > 0 ? std::min(1.0, qp / pin) : 0.0;
            Rm.at(P) = pout > 0 ? std::min(1.0, qm / pout) : 0.0;
          }
      fill_cell_ghosts(Rp, dec);
      fill_cell_ghosts(Rm, dec);
      // Limited fluxes applied to QL; the remainder stays in A for the next iteration.
      FaceVector& lim = ws.lim;
      for (auto& c : lim.comp) c.fill(0.0);
      for (int d = 0; d < 3; ++d) {
        Array3& ad = A.comp[static_cast<std::size_t>(d)];
        Array3& lm = lim.comp[static_cast<std::size_t>(d)];
        for_flux_faces(g, bc, d, [&](int i, int j, int k) {
          const I3 P{i, j, k};
          const I3 L = sh(P, d, -1);
          const double a = ad.at(P);
          if (a == 0.0) return;
          const double lam = a > 0 ? std::min(Rp.at(P), Rm.at(L)) : std::min(Rp.at(L), Rm.at(P));
          lm.at(P) = lam * a;
          ad.at(P) = (1.0 - lam) * a;
        });
        if (bc.periodic(d)) fill_face_ghosts(lm, d, bc);
      }
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i) {
            const I3 P{i, j, k};
            double net = 0.0;
            for (int d = 0; d < 3; ++d)
              net += lim.comp[static_cast<std::size_t>(d)].at(sh(P, d, 1)) -
                     lim.comp[static_cast<std::size_t>(d)].at(P);
            QL.at(P) -= ds / V * net;
          }
      for (int d = 0; d < 3; ++d)
        if (bc.periodic(d)) fill_face_ghosts(A.comp[static_cast<std::size_t>(d)], d, bc);
    }
    // New α_1 = (α_f α_1) / α_f^{new}; record extrema before clipping.
    const double smin = dec.max(deterministic_max(
        nz,
        [&](int k) {
          double m = -1e300;
          for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) m = std::max(m, -QL(i, j, k) / af1(i, j, k));
          return m;
        },
        -1e300, g.cells()));
    const double smax = dec.max(deterministic_max(
        nz,
        [&](int k) {
          double m = -1e300;
          for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) m = std::max(m, QL(i, j, k) / af1(i, j, k));
          return m;
        },
        -1e300, g.cells()));
    gmin = std::min(gmin, -smin);
    gmax = std::max(gmax, smax);
#pragma omp parallel for schedule(static) if (nx * ny * nz >= kParallelMinCells)
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) alpha1(i, j, k) = std::clamp(QL(i, j, k) / af1(i, j, k), 0.0, 1.0);
  }
  fill_cell_ghosts(alpha1, dec);
  st.alpha_min = gmin;
  st.alpha_max = gmax;
  return st;
}

}  // namespace grainflow::fluid
