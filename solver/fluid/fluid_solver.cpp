// FluidSolver: PISO on the MAC grid with a bounded VOF free surface; see fluid_solver.hpp.
#include "grainflow/solver/fluid/fluid_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "grainflow/solver/fluid/boundary.hpp"
#include "grainflow/solver/fluid/momentum.hpp"
#include "grainflow/solver/fluid/parallel.hpp"

namespace grainflow::fluid {

namespace {
using I3 = std::array<int, 3>;
inline I3 sh(I3 p, int d, int s) {
  p[static_cast<std::size_t>(d)] += s;
  return p;
}
inline std::size_t flat(const Grid& g, int i, int j, int k) {
  return static_cast<std::size_t>(i + g.n[0] * (j + g.n[1] * k));
}
template <class Fn>
void for_cells(const Grid& g, Fn fn) {
#pragma omp parallel for schedule(static) if (g.cells() >= kParallelMinCells)
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) fn(i, j, k);
}
}  // namespace

FluidConfig FluidSolver::normalized_config(FluidConfig cfg) {
  cfg.validate();
  for (int d = 0; d < 3; ++d)
    cfg.grid.collapsed[static_cast<std::size_t>(d)] =
        cfg.grid.n[static_cast<std::size_t>(d)] == 1 && cfg.bc.periodic(d);
  return cfg;
}

FluidSolver::FluidSolver(FluidConfig cfg) : cfg_(normalized_config(std::move(cfg))) {
  set_domain(cfg_.grid);
  own_dec_ = std::make_unique<SerialDecomposition>(cfg_.grid, cfg_.bc);
  dec_ = own_dec_.get();
  allocate();
}

FluidSolver::FluidSolver(FluidConfig cfg, FluidDecomposition& dec)
    : cfg_(normalized_config(std::move(cfg))), dec_(&dec) {
  const Grid& box = dec.grid();
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    if (box.h[du] != cfg_.grid.h[du] || box.collapsed[du] != cfg_.grid.collapsed[du] ||
        box.n[du] > cfg_.grid.n[du])
      throw std::invalid_argument("FluidSolver: the decomposition's box is not a part of the grid");
  }
  set_domain(cfg_.grid);
  cfg_.grid = box;
  cfg_.bc = dec.boundaries();
  allocate();
}

void FluidSolver::set_domain(const Grid& whole) {
  for (std::size_t d = 0; d < 3; ++d) {
    domain_lo_[d] = whole.origin[d];
    domain_hi_[d] = whole.origin[d] + whole.n[d] * whole.h[d];
  }
}

void FluidSolver::allocate() {
  const Grid& g = cfg_.grid;
  af_ = make_cell_field(g, 1.0);
  af_next_ = make_cell_field(g, 1.0);
  alpha1_ = make_cell_field(g, 0.0);
  rho_ = make_cell_field(g);
  mu_ = make_cell_field(g);
  am_ = make_cell_field(g);
  p_ = make_cell_field(g);
  K_ = make_cell_field(g);
  kappa_ = make_cell_field(g);
  for (auto& s : S_) s = make_cell_field(g);
  u_ = make_face_vector(g);
  u_old_ = u_;
  phi_ = u_;
  adv_ = u_;
  visc_ = u_;
  vdiag_ = u_;
  A_ = u_;
  H_ = u_;
  body_ = u_;
  dface_ = u_;
  b_.assign(static_cast<std::size_t>(g.cells()), 0.0);
  x_ = b_;
  for (auto& c : coeff_) c.assign(b_.size(), 0.0);
  psolver_ = dec_->make_pressure_solver();
  update_properties();
}

void FluidSolver::fill_state_ghosts() {
  fill_cell_ghosts(K_, *dec_);
  for (auto& s : S_) fill_cell_ghosts(s, *dec_);
  fill_velocity_ghosts(u_, *dec_);
  for (int c = 0; c < 3; ++c) fill_face_ghosts(phi_.comp[static_cast<std::size_t>(c)], c, *dec_);
  update_properties();
  fill_pressure_ghosts();
}

void FluidSolver::update_properties() {
  const Phase w = cfg_.water, a = cfg_.air;
  fill_cell_ghosts(alpha1_, *dec_);
  fill_cell_ghosts(af_, *dec_);
  fill_cell_ghosts(af_next_, *dec_);
  auto& r = rho_.raw();
  auto& m = mu_.raw();
  auto& am = am_.raw();
  const auto& al = alpha1_.raw();
  const auto& an = af_next_.raw();
  // Whole padded arrays: ghosts follow from the ghosts of α_1 and α_f.
#pragma omp parallel for schedule(static) if (r.size() >= static_cast <std::size_t>(kParallelMinCells))
  for (std::size_t q = 0; q < r.size(); ++q) {
    const double x = std::clamp(al[q], 0.0, 1.0);
    r[q] = x * w.rho + (1 - x) * a.rho;  // ρ_f = α_1 ρ_1 + (1 − α_1) ρ_2
    m[q] = x * w.mu + (1 - x) * a.mu;    // μ_f = α_1 μ_1 + (1 − α_1) μ_2
    am[q] = an[q] * m[q];
  }
}

void FluidSolver::set_alpha1(const std::function<double(double, double, double)>& f) {
  const Grid& g = cfg_.grid;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i)
        alpha1_(i, j, k) = std::clamp(f(g.center(0, i), g.center(1, j), g.center(2, k)), 0.0, 1.0);
  update_properties();
}

void FluidSolver::set_alpha1_indicator(const std::function<bool(double, double, double)>& inside, int s) {
  const Grid& g = cfg_.grid;
  s = std::max(1, s);
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) {
        int hit = 0;
        for (int c = 0; c < s; ++c)
          for (int b = 0; b < s; ++b)
            for (int a = 0; a < s; ++a) {
              const double x = g.face(0, i) + (a + 0.5) / s * g.h[0];
              const double y = g.face(1, j) + (b + 0.5) / s * g.h[1];
              const double z = g.face(2, k) + (c + 0.5) / s * g.h[2];
              hit += inside(x, y, z) ? 1 : 0;
            }
        alpha1_(i, j, k) = static_cast<double>(hit) / (s * s * s);
      }
  update_properties();
}

void FluidSolver::set_velocity(const std::function<Vec3(double, double, double)>& f) {
  const Grid& g = cfg_.grid;
  for (int c = 0; c < 3; ++c) {
    Array3& q = u_.comp[static_cast<std::size_t>(c)];
    for (int k = 0; k < q.nz(); ++k)
      for (int j = 0; j < q.ny(); ++j)
        for (int i = 0; i < q.nx(); ++i) {
          const double x = c == 0 ? g.face(0, i) : g.center(0, i);
          const double y = c == 1 ? g.face(1, j) : g.center(1, j);
          const double z = c == 2 ? g.face(2, k) : g.center(2, k);
          q(i, j, k) = f(x, y, z)[static_cast<std::size_t>(c)];
        }
  }
  fill_velocity_ghosts(u_, *dec_);
}

void FluidSolver::set_void_fraction(const Array3& a) {
  const Grid& g = cfg_.grid;
  if (a.nx() != g.n[0] || a.ny() != g.n[1] || a.nz() != g.n[2])
    throw std::invalid_argument("FluidSolver::set_void_fraction: field size does not match the grid");
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) {
        const double v = a(i, j, k);
        if (!(v > 0.0 && v <= 1.0))
          throw std::invalid_argument("FluidSolver::set_void_fraction: alpha_f = " + std::to_string(v) +
                                      " outside (0, 1] in cell (" + std::to_string(i) + ", " +
                                      std::to_string(j) + ", " + std::to_string(k) + ")");
        af_next_(i, j, k) = v;
      }
  fill_cell_ghosts(af_next_, *dec_);
}

void FluidSolver::set_void_fraction_now(const Array3& a) {
  set_void_fraction(a);
  af_ = af_next_;
  update_properties();
}

double FluidSolver::gx(const I3& P, int d) const {
  const Grid& g = cfg_.grid;
  double s = 0.0;
  for (int e = 0; e < 3; ++e) {
    const double x =
        e == d ? g.face(e, P[static_cast<std::size_t>(e)]) : g.center(e, P[static_cast<std::size_t>(e)]);
    s += cfg_.gravity[static_cast<std::size_t>(e)] * x;
  }
  return s;
}

void FluidSolver::compute_curvature() {
  // κ = −∇·n̂ (CSF, Brackbill, Kothe & Zemach 1992), n̂ from α_1 smoothed by two passes of the 1-2-1 filter
  // along each direction: the sharp MULES profile gives noisy curvature (17 % error in the Laplace jump of a
  // 2-D drop of radius 8 cells without it).
  const Grid& g = cfg_.grid;
  Array3 sm = alpha1_, tmp = alpha1_;
  for (int pass = 0; pass < 2; ++pass)
    for (int d = 0; d < 3; ++d) {
      if (sm.stride(d) == 0) continue;
      fill_cell_ghosts(sm, *dec_);
      for_cells(g, [&](int i, int j, int k) {
        const I3 P{i, j, k};
        tmp.at(P) = 0.25 * sm.at(sh(P, d, -1)) + 0.5 * sm.at(P) + 0.25 * sm.at(sh(P, d, 1));
      });
      std::swap(sm, tmp);
    }
  fill_cell_ghosts(sm, *dec_);
  for_cells(g, [&](int i, int j, int k) {
    const I3 P{i, j, k};
    double div = 0.0;
    for (int d = 0; d < 3; ++d) {
      if (g.n[static_cast<std::size_t>(d)] == 1) continue;
      div +=
          (face_normal(g, sm, d, sh(P, d, 1)) - face_normal(g, sm, d, P)) / g.h[static_cast<std::size_t>(d)];
    }
    kappa_.at(P) = -div;
  });
  fill_cell_ghosts(kappa_, *dec_);
}

void FluidSolver::build_h(const FaceVector& u, double dt) {
  const Grid& g = cfg_.grid;
  viscous(g, cfg_.bc, u, am_, visc_, vdiag_);
  // All cell fields share one layout, and all face fields of one component another: index once.
  const double *af = af_next_.data(), *rho = rho_.data(), *K = K_.data();
  for (int c = 0; c < 3; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    const std::ptrdiff_t cs = rho_.stride(c);
    const double *S = S_[cu].data(), *u0 = u_old_.comp[cu].data(), *adv = adv_.comp[cu].data(),
                 *vis = visc_.comp[cu].data(), *body = body_.comp[cu].data();
    double *A = A_.comp[cu].data(), *H = H_.comp[cu].data();
    const Array3& layout = A_.comp[cu];
    for_unknown_faces(g, cfg_.bc, c, [&](int i, int j, int k) {
      const std::size_t f = layout.index(i, j, k), P = rho_.index(i, j, k), L = P - cs;
      const double a = 0.5 * (af[P] + af[L]);
      const double r = 0.5 * (rho[P] + rho[L]);
      const double m = a * r / dt;
      A[f] = m + 0.5 * (K[P] + K[L]);
      H[f] = m * u0[f] - a * r * adv[f] + vis[f] + 0.5 * (S[P] + S[L]) + body[f];
    });
  }
}

double FluidSolver::open_face_pressure(const I3& F, int d, const I3& inside) const {
  // P_m on an open face: P = p_atm = 0 there, so P_m = −ρ_b g·X_b with ρ_b the adjacent cell's density.
  return -rho_.at(inside) * gx(F, d);
}

void FluidSolver::assemble_pressure(double dt) {
  const Grid& g = cfg_.grid;
  const double V = g.cell_volume();
  // Face pass: predicted flux φ̂ = α_f S H/A (into phi_, overwritten by correct_velocity) and the
  // coefficient D = α_f²/A · S/h of every unknown face (walls keep 0).
  const double* af = af_next_.data();
  for (int c = 0; c < 3; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    const double area = g.face_area(c), area_h = area / g.h[cu];
    const std::ptrdiff_t cs = af_next_.stride(c);
    const double *A = A_.comp[cu].data(), *H = H_.comp[cu].data();
    double *ph = phi_.comp[cu].data(), *D = dface_.comp[cu].data();
    const Array3& layout = A_.comp[cu];
    for_unknown_faces(g, cfg_.bc, c, [&](int i, int j, int k) {
      const std::size_t f = layout.index(i, j, k), P = af_next_.index(i, j, k);
      const double a = 0.5 * (af[P] + af[P - cs]);
      ph[f] = area * a * H[f] / A[f];
      D[f] = a * a / A[f] * area_h;
    });
    fill_face_ghosts(phi_.comp[cu], c, *dec_);
    fill_face_ghosts(dface_.comp[cu], c, *dec_);
  }
  // Cell pass: b = −V Δα_f/Δt − Σ_out φ̂ (+ open-face Dirichlet terms); coefficients per cell face.
  for_cells(g, [&](int i, int j, int k) {
    const I3 P{i, j, k};
    const std::size_t m = flat(g, i, j, k);
    double b = -V * (af_next_.at(P) - af_.at(P)) / dt;
    for (int d = 0; d < 3; ++d) {
      const auto du = static_cast<std::size_t>(d);
      const int n = g.n[du];
      double& clo = coeff_[static_cast<std::size_t>(2 * d)][m];
      double& chi = coeff_[static_cast<std::size_t>(2 * d + 1)][m];
      const bool periodic = cfg_.bc.periodic(d);
      if (periodic && n == 1) {  // self-coupling: cancels
        clo = chi = 0.0;
        continue;
      }
      const Array3& ph = phi_.comp[du];
      const Array3& D = dface_.comp[du];
      const I3 H = sh(P, d, 1);
      b -= ph.at(H) - ph.at(P);
      clo = D.at(P);
      chi = D.at(H);
      if (!periodic) {
        if (P[du] == 0 && cfg_.bc.at(d, 0).kind == BcKind::kOpen) {
          clo *= 2.0;  // half-cell distance to the boundary value
          b += clo * open_face_pressure(P, d, P);
        }
        if (P[du] == n - 1 && cfg_.bc.at(d, 1).kind == BcKind::kOpen) {
          chi *= 2.0;
          b += chi * open_face_pressure(H, d, P);
        }
      }
    }
    b_[m] = b;
  });
}

void FluidSolver::fill_pressure_ghosts() {
  const Grid& g = cfg_.grid;
  fill_cell_ghosts(p_, *dec_);
  // Open faces: the first ghost holds 2 P_b − P_inside so that face differences see the boundary value.
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    for (int side = 0; side < 2; ++side) {
      if (cfg_.bc.at(d, side).kind != BcKind::kOpen) continue;
      const int a = (d + 1) % 3, bdir = (d + 2) % 3;
      for (int jb = 0; jb < g.n[static_cast<std::size_t>(bdir)]; ++jb)
        for (int ja = 0; ja < g.n[static_cast<std::size_t>(a)]; ++ja) {
          I3 in{0, 0, 0};
          in[static_cast<std::size_t>(a)] = ja;
          in[static_cast<std::size_t>(bdir)] = jb;
          in[du] = side ? g.n[du] - 1 : 0;
          I3 F = in;
          if (side) F[du] += 1;
          const I3 ghost = sh(in, d, side ? 1 : -1);
          p_.at(ghost) = 2.0 * open_face_pressure(F, d, in) - p_.at(in);
        }
    }
  }
}

void FluidSolver::correct_velocity() {
  // u = H/A − (α_f/A) ∂P_m/∂n on every unknown face; φ = α_f u S.
  const Grid& g = cfg_.grid;
  const double *af = af_next_.data(), *p = p_.data();
  for (int c = 0; c < 3; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    const double hc = g.h[cu], area = g.face_area(c);
    const bool flat = g.n[cu] == 1 && cfg_.bc.periodic(c);
    const std::ptrdiff_t cs = p_.stride(c);
    const double *A = A_.comp[cu].data(), *H = H_.comp[cu].data();
    double *u = u_.comp[cu].data(), *phi = phi_.comp[cu].data();
    const Array3& layout = A_.comp[cu];
    for_unknown_faces(g, cfg_.bc, c, [&](int i, int j, int k) {
      const std::size_t f = layout.index(i, j, k), P = p_.index(i, j, k), L = P - cs;
      const double a = 0.5 * (af[P] + af[L]);
      const double grad = flat ? 0.0 : (p[P] - p[L]) / hc;
      const double v = (H[f] - a * grad) / A[f];
      u[f] = v;
      phi[f] = a * area * v;
    });
    fill_face_ghosts(phi_.comp[cu], c, *dec_);
  }
  fill_velocity_ghosts(u_, *dec_);
}

namespace {
// Water of cell C split between its low and high half along d (each half holds at most 1/2 of the cell):
// 1-D slab reconstruction, the water sits on the side of the wetter neighbour (centred when they are equal).
void water_halves(const Array3& a1, const I3& C, int d, double& lo, double& hi) {
  const double a = std::clamp(a1.at(C), 0.0, 1.0), am = a1.at(sh(C, d, -1)), ap = a1.at(sh(C, d, 1));
  if (ap > am) {
    hi = std::min(a, 0.5);
    lo = a - hi;
  } else if (ap < am) {
    lo = std::min(a, 0.5);
    hi = a - lo;
  } else {
    lo = hi = 0.5 * a;
  }
}
}  // namespace

void FluidSolver::compute_body() {
  // Face body force: −α_f (g·X) ∂ρ_f/∂n + α_f (ρ*_f − ρ̄_f) g_n + σ κ ∂α_1/∂n (balanced with ∂P_m/∂n).
  //
  // With P = P_m + ρ g·X the first and the P_m term are −α_f ∂P/∂n + α_f ρ̄_f g_n, ρ̄_f = (ρ_L + ρ_P)/2: the
  // weight of the staggered cell between the centres of L and P, as if each cell's water were spread evenly
  // over it. A cell just above a flat free surface holding a thin film α_1 = δ then puts δ/2 of the film's
  // weight above its centre, on the air–air face above; where δ varies along the surface (a surface rising
  // and falling by micrometres over a breathing bed) the air's pressure varies horizontally with no gravity
  // to balance it, and the light air is accelerated at ~ g h ∂δ/∂x (ρ_1 − ρ_2)/(2 ρ_2) (0.05 m/s after 0.6 s
  // in FluidVerification.BreathingBedNoSpuriousAirFlow). The gravity term uses instead the weight ρ*_f of
  // the water actually between the two centres, with each cell's water placed on the side of its wetter
  // neighbour along n (water_halves): ρ*_f = ρ_2 + (ρ_1 − ρ_2)(w_hi(L) + w_lo(P)). ρ*_f = ρ̄_f wherever
  // α_1 does not vary along n or jumps 1 → 0 on the face (still water, interface on a face, unchanged), and
  // Σ ρ*_f = Σ ρ̄_f down a column (the column weight is unchanged, only placed below the film).
  const Grid& g = cfg_.grid;
  const double sigma = cfg_.sigma;
  const double r1 = cfg_.water.rho, r2 = cfg_.air.rho;
  for (int c = 0; c < 3; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    const double hc = g.h[cu], gc = cfg_.gravity[cu];
    const bool flat = g.n[cu] == 1 && cfg_.bc.periodic(c);
    for_unknown_faces(g, cfg_.bc, c, [&](int i, int j, int k) {
      const I3 F{i, j, k};
      const I3 L = sh(F, c, -1);
      const double af = 0.5 * (af_next_.at(F) + af_next_.at(L));
      double b = -af * gx(F, c) * (rho_.at(F) - rho_.at(L)) / hc;
      if (gc != 0.0 && !flat) {
        double lo_l = 0.0, hi_l = 0.0, lo_p = 0.0, hi_p = 0.0;
        const int n = g.n[cu];
        if ((F[cu] == 0 && cfg_.bc.at(c, 0).kind == BcKind::kOpen) ||
            (F[cu] == n && cfg_.bc.at(c, 1).kind == BcKind::kOpen)) {
          // Open face (P = 0, open_face_pressure): the Dirichlet value puts the weight ρ_in g h/2 of the
          // half cell between the centre and the face in the inside cell's pressure. Same correction with
          // the water of that half only: ρ*_half = ρ_2 + (ρ_1 − ρ_2) 2 w_half.
          const bool lo_face = F[cu] == 0;
          const I3 in = lo_face ? F : L;
          water_halves(alpha1_, in, c, lo_p, hi_p);
          const double rho_half = r2 + (r1 - r2) * 2.0 * (lo_face ? lo_p : hi_p);
          b += af * (rho_half - rho_.at(in)) * gc;
        } else {
          water_halves(alpha1_, L, c, lo_l, hi_l);
          water_halves(alpha1_, F, c, lo_p, hi_p);
          const double rho_star = r2 + (r1 - r2) * (hi_l + lo_p);
          b += af * (rho_star - 0.5 * (rho_.at(F) + rho_.at(L))) * gc;
        }
      }
      if (sigma > 0) b += sigma * 0.5 * (kappa_.at(F) + kappa_.at(L)) * (alpha1_.at(F) - alpha1_.at(L)) / hc;
      body_.comp[cu].at(F) = b;
    });
  }
}

StepReport FluidSolver::step(double dt) {
  if (!(dt > 0)) throw std::invalid_argument("FluidSolver::step: dt must be > 0");
  const Grid& g = cfg_.grid;
  StepReport rep;
  rep.dt = dt;
  update_properties();
  fill_cell_ghosts(K_, *dec_);
  for (auto& s : S_) fill_cell_ghosts(s, *dec_);
  fill_velocity_ghosts(u_, *dec_);
  u_old_ = u_;
  if (cfg_.sigma > 0) compute_curvature();
  advection(g, cfg_.bc, u_old_, adv_);
  compute_body();
  // Predictor with the old pressure.
  build_h(u_old_, dt);
  fill_pressure_ghosts();
  correct_velocity();
  // PISO correctors: H re-evaluated with the latest velocity, pressure solved, velocity corrected.
  bool built = false;
  for (int corr = 0; corr < cfg_.n_correctors; ++corr) {
    build_h(u_, dt);
    assemble_pressure(dt);
    if (!built) {
      psolver_->build(coeff_);
      built = true;
    }
    for_cells(g, [&](int i, int j, int k) { x_[flat(g, i, j, k)] = p_(i, j, k); });
    rep.pressure.push_back(psolver_->solve(b_, x_, cfg_.pressure_tol, cfg_.pressure_max_iter));
    for_cells(g, [&](int i, int j, int k) { p_(i, j, k) = x_[flat(g, i, j, k)]; });
    fill_pressure_ghosts();
    correct_velocity();
  }
  // Continuity check.
  const double V = g.cell_volume();
  rep.max_divergence = dec_->max(deterministic_max(
      g.n[2],
      [&](int k) {
        double mx = 0.0;
        for (int j = 0; j < g.n[1]; ++j)
          for (int i = 0; i < g.n[0]; ++i) {
            const I3 P{i, j, k};
            double s = V * (af_next_.at(P) - af_.at(P)) / dt;
            for (int d = 0; d < 3; ++d)
              s += phi_.comp[static_cast<std::size_t>(d)].at(sh(P, d, 1)) -
                   phi_.comp[static_cast<std::size_t>(d)].at(P);
            mx = std::max(mx, std::abs(s) / V);
          }
        return mx;
      },
      0.0, g.cells()));
  rep.vof =
      advance_vof(*dec_, phi_, af_, af_next_, dt, cfg_.c_alpha, cfg_.alpha_subcycles_max, alpha1_, vof_work_);
  af_ = af_next_;
  update_properties();
  time_ += dt;
  dt_old_ = dt;
  ++steps_;
  rep.time = time_;
  return rep;
}

TimeStepLimits FluidSolver::suggest_time_step() const {
  return stable_time_step(cfg_, *dec_, u_, af_, dt_old_);
}

StepReport FluidSolver::advance() {
  return step(suggest_time_step().chosen);
}

int FluidSolver::advance_to(double t_end) {
  int n = 0;
  while (time_ < t_end * (1 - 1e-12)) {
    double dt = suggest_time_step().chosen;
    const double left = t_end - time_;
    if (dt >= left) {
      dt = left;
    } else if (dt > 0.5 * left) {
      dt = 0.5 * left;  // two near-equal last steps instead of one tiny one
    }
    const double keep = dt_old_;
    step(dt);
    if (dt == left && keep > 0) dt_old_ = std::max(dt_old_, keep);
    ++n;
  }
  return n;
}

void FluidSolver::set_hydrostatic_pressure() {
  // One pressure solve with u = 0 and only the body forces in H (Δt = 1 s, no α_f change): P_m then balances
  // gravity and surface tension in the discrete sense used by the momentum equation.
  const Grid& g = cfg_.grid;
  update_properties();
  if (cfg_.sigma > 0) compute_curvature();
  compute_body();
  for (int c = 0; c < 3; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    for_unknown_faces(g, cfg_.bc, c, [&](int i, int j, int k) {
      const I3 F{i, j, k};
      const I3 L = sh(F, c, -1);
      const double af = 0.5 * (af_.at(F) + af_.at(L));
      const double rho = 0.5 * (rho_.at(F) + rho_.at(L));
      A_.comp[cu].at(F) = af * rho;
      H_.comp[cu].at(F) = body_.comp[cu].at(F);
    });
  }
  const Array3 keep = af_next_;
  af_next_ = af_;
  fill_cell_ghosts(af_next_, *dec_);
  assemble_pressure(1.0);
  af_next_ = keep;
  fill_cell_ghosts(af_next_, *dec_);
  psolver_->build(coeff_);
  std::fill(x_.begin(), x_.end(), 0.0);
  psolver_->solve(b_, x_, cfg_.pressure_tol, cfg_.pressure_max_iter);
  for_cells(g, [&](int i, int j, int k) { p_(i, j, k) = x_[flat(g, i, j, k)]; });
  fill_pressure_ghosts();
}

// ---- read-out
// ----------------------------------------------------------------------------------------------

Vec3 FluidSolver::cell_velocity(int i, int j, int k) const {
  Vec3 v{};
  const I3 P{i, j, k};
  for (int d = 0; d < 3; ++d) {
    const Array3& q = u_.comp[static_cast<std::size_t>(d)];
    v[static_cast<std::size_t>(d)] = 0.5 * (q.at(P) + q.at(sh(P, d, 1)));
  }
  return v;
}

double FluidSolver::cell_pressure(int i, int j, int k) const {
  const Grid& g = cfg_.grid;
  double gX = 0.0;
  const I3 P{i, j, k};
  for (int d = 0; d < 3; ++d)
    gX += cfg_.gravity[static_cast<std::size_t>(d)] * g.center(d, P[static_cast<std::size_t>(d)]);
  return p_(i, j, k) + rho_(i, j, k) * gX;
}

Vec3 FluidSolver::cell_pressure_gradient(int i, int j, int k) const {
  const Grid& g = cfg_.grid;
  Vec3 out{};
  const I3 P{i, j, k};
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    const int n = g.n[du];
    double sum = 0.0;
    int cnt = 0;
    if (!(n == 1 && cfg_.bc.periodic(d))) {
      for (int side = 0; side < 2; ++side) {
        const I3 F = side ? sh(P, d, 1) : P;
        const int fi = F[du];
        if (!cfg_.bc.periodic(d) && ((fi == 0 && cfg_.bc.at(d, 0).kind == BcKind::kWall) ||
                                     (fi == n && cfg_.bc.at(d, 1).kind == BcKind::kWall)))
          continue;
        const I3 L = sh(F, d, -1);
        // ∂P_m/∂n + (g·X) ∂ρ/∂n on the face.
        sum += (p_.at(F) - p_.at(L)) / g.h[du] + gx(F, d) * (rho_.at(F) - rho_.at(L)) / g.h[du];
        ++cnt;
      }
    }
    out[du] = (cnt ? sum / cnt : 0.0) + rho_(i, j, k) * cfg_.gravity[du];
  }
  return out;
}

std::array<int, 3> FluidSolver::cell_of(const Vec3& x) const {
  const Grid& g = cfg_.grid;
  I3 c{};
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    c[du] = std::clamp(static_cast<int>(std::floor((x[du] - g.origin[du]) / g.h[du])), 0, g.n[du] - 1);
  }
  return c;
}

namespace {
// Trilinear interpolation of a padded field whose entries sit at origin + (i + off_d) h along d: x clamped
// to the whole grid [domain_lo, domain_hi], the lower corner's index to [lo, hi - 1].
double trilinear(const Grid& g, const Array3& f, const Vec3& x, const std::array<double, 3>& off,
                 const std::array<int, 3>& lo, const std::array<int, 3>& hi, const Vec3& domain_lo,
                 const Vec3& domain_hi) {
  I3 i0{};
  std::array<double, 3> w{};
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    const double xl = std::clamp(x[du], domain_lo[du], domain_hi[du]);
    const double t = (xl - g.origin[du]) / g.h[du] - off[du];
    int a = static_cast<int>(std::floor(t));
    a = std::clamp(a, lo[du], std::max(lo[du], hi[du] - 1));
    i0[du] = a;
    w[du] = std::clamp(t - a, 0.0, 1.0);
  }
  double s = 0.0;
  for (int c = 0; c < 8; ++c) {
    I3 q = i0;
    double wt = 1.0;
    for (int d = 0; d < 3; ++d) {
      const auto du = static_cast<std::size_t>(d);
      const int bit = (c >> d) & 1;
      q[du] += bit;
      wt *= bit ? w[du] : 1.0 - w[du];
    }
    if (wt != 0.0) s += wt * f.at(q);
  }
  return s;
}
}  // namespace

std::array<std::array<int, 3>, 2> FluidSolver::probe_range(int face_component) const {
  // Cell-centred entries: the lower corner in [-1, n - 1] (the ghost beyond a wall holds its boundary
  // value); faces normal to c: [0, n - 1] along c. On a side facing another box the halo's cells take part
  // too, so a probe near (or, by less than a cell, beyond) the cut reads the neighbour's values.
  std::array<int, 3> lo{-1, -1, -1}, hi{cfg_.grid.n[0], cfg_.grid.n[1], cfg_.grid.n[2]};
  if (face_component >= 0) lo[static_cast<std::size_t>(face_component)] = 0;
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    if (cfg_.bc.at(d, 0).kind == BcKind::kNeighbour) lo[du] = -kGhost;
    if (cfg_.bc.at(d, 1).kind == BcKind::kNeighbour) hi[du] = cfg_.grid.n[du] + kGhost - 1;
  }
  return {lo, hi};
}

Vec3 FluidSolver::velocity_at(const Vec3& x) const {
  const Grid& g = cfg_.grid;
  Vec3 v{};
  for (int c = 0; c < 3; ++c) {
    std::array<double, 3> off{0.5, 0.5, 0.5};
    off[static_cast<std::size_t>(c)] = 0.0;
    const auto [lo, hi] = probe_range(c);
    v[static_cast<std::size_t>(c)] =
        trilinear(g, u_.comp[static_cast<std::size_t>(c)], x, off, lo, hi, domain_lo_, domain_hi_);
  }
  return v;
}

double FluidSolver::alpha1_at(const Vec3& x) const {
  const auto [lo, hi] = probe_range(-1);
  return trilinear(cfg_.grid, alpha1_, x, {0.5, 0.5, 0.5}, lo, hi, domain_lo_, domain_hi_);
}
double FluidSolver::density_at(const Vec3& x) const {
  const auto [lo, hi] = probe_range(-1);
  return trilinear(cfg_.grid, rho_, x, {0.5, 0.5, 0.5}, lo, hi, domain_lo_, domain_hi_);
}
double FluidSolver::viscosity_at(const Vec3& x) const {
  const auto [lo, hi] = probe_range(-1);
  return trilinear(cfg_.grid, mu_, x, {0.5, 0.5, 0.5}, lo, hi, domain_lo_, domain_hi_);
}
Vec3 FluidSolver::pressure_gradient_at(const Vec3& x) const {
  const I3 c = cell_of(x);
  return cell_pressure_gradient(c[0], c[1], c[2]);
}

double FluidSolver::water_volume() const {
  const Grid& g = cfg_.grid;
  return g.cell_volume() * dec_->sum(deterministic_sum(
                               g.n[2],
                               [&](int k) {
                                 double s = 0.0;
                                 for (int j = 0; j < g.n[1]; ++j)
                                   for (int i = 0; i < g.n[0]; ++i) s += af_(i, j, k) * alpha1_(i, j, k);
                                 return s;
                               },
                               g.cells()));
}

double FluidSolver::max_speed() const {
  const Grid& g = cfg_.grid;
  return dec_->max(deterministic_max(
      g.n[2],
      [&](int k) {
        double m = 0.0;
        for (int j = 0; j < g.n[1]; ++j)
          for (int i = 0; i < g.n[0]; ++i) {
            const Vec3 v = cell_velocity(i, j, k);
            m = std::max(m, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
          }
        return m;
      },
      0.0, g.cells()));
}

double FluidSolver::kinetic_energy() const {
  const Grid& g = cfg_.grid;
  return g.cell_volume() * dec_->sum(deterministic_sum(
                               g.n[2],
                               [&](int k) {
                                 double s = 0.0;
                                 for (int j = 0; j < g.n[1]; ++j)
                                   for (int i = 0; i < g.n[0]; ++i) {
                                     const Vec3 v = cell_velocity(i, j, k);
                                     s += 0.5 * af_(i, j, k) * rho_(i, j, k) *
                                          (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                                   }
                                 return s;
                               },
                               g.cells()));
}

}  // namespace grainflow::fluid
