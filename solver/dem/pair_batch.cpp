#include "grainflow/solver/dem/pair_batch.hpp"

#include <cmath>
#include <utility>

#include "grainflow/solver/dem/contact/contact_law.hpp"
#include "grainflow/solver/dem/contact/normal_models.hpp"
#include "grainflow/solver/dem/loop_hints.hpp"
#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem {
namespace {

// The batch fields the law reads per pair (the geometry's inputs) and writes (its outputs).
struct LawInputs {
  const double *dx, *dy, *dz, *rsq, *ri, *rj, *mi, *mj, *vrx, *vry, *vrz, *wix, *wiy, *wiz, *wjx, *wjy, *wjz;
  const double* law[kMaxLawConstants];
};
struct LawOutputs {
  double *fx, *fy, *fz, *tx, *ty, *tz, *ex, *ey, *ez, *crj, *ratio;
};

LawInputs law_inputs(const PairBatch& b) {
  using F = PairBatch;
  LawInputs in{b.field(F::kDx),  b.field(F::kDy),  b.field(F::kDz),
               b.field(F::kRsq), b.field(F::kRi),  b.field(F::kRj),
               b.field(F::kMi),  b.field(F::kMj),  b.field(F::kVrx),
               b.field(F::kVry), b.field(F::kVrz), b.field(F::kWix),
               b.field(F::kWiy), b.field(F::kWiz), b.field(F::kWjx),
               b.field(F::kWjy), b.field(F::kWjz), {}};
  for (std::size_t f = 0; f < kMaxLawConstants; ++f) in.law[f] = b.field(static_cast<F::Field>(F::kLaw0 + f));
  return in;
}

LawOutputs law_outputs(PairBatch& b) {
  using F = PairBatch;
  return {b.field(F::kFx), b.field(F::kFy),  b.field(F::kFz),   b.field(F::kTx),
          b.field(F::kTy), b.field(F::kTz),  b.field(F::kEx),   b.field(F::kEy),
          b.field(F::kEz), b.field(F::kCrj), b.field(F::kRatio)};
}

// Pair m's geometry as the one-pass loop built it (pair_batch.hpp, pass 2); crj: the partner's lever arm.
[[gnu::always_inline]] inline ContactGeometry pair_geometry(const LawInputs& in, std::size_t m, double& crj) {
  const double r = std::sqrt(in.rsq[m]);
  const double rinv = 1.0 / r;
  const double radsum = in.ri[m] + in.rj[m];
  ContactGeometry geo;
  geo.en = {in.dx[m] * rinv, in.dy[m] * rinv, in.dz[m] * rinv};
  geo.deltan = radsum - r;
  geo.reff = in.ri[m] * in.rj[m] / radsum;
  geo.meff = in.mi[m] * in.mj[m] / (in.mi[m] + in.mj[m]);
  geo.cri = in.ri[m] - 0.5 * geo.deltan;
  crj = in.rj[m] - 0.5 * geo.deltan;
  const Vec3 wi{in.wix[m], in.wiy[m], in.wiz[m]};
  const Vec3 wj{in.wjx[m], in.wjy[m], in.wjz[m]};
  geo.vr = {in.vrx[m], in.vry[m], in.vrz[m]};
  geo.w_lever = geo.cri * wi + crj * wj;
  geo.w_roll = wi - wj;
  return geo;
}

// A part's history of pair m from its batch fields, and back (the part's kSize values, contact_history.hpp).
template <class History, std::size_t N>
[[gnu::always_inline]] inline History load_history(const std::array<double*, N>& f, std::size_t m) {
  History h;
  for (std::size_t c = 0; c < N; ++c) h.values()[c] = f[c][m];
  return h;
}
template <class History, std::size_t N>
[[gnu::always_inline]] inline void store_history(const std::array<double*, N>& f, std::size_t m,
                                                 const History& h) {
  for (std::size_t c = 0; c < N; ++c) f[c][m] = h.values()[c];
}

[[gnu::always_inline]] inline void store_law_outputs(const LawOutputs& out, std::size_t m,
                                                     const ContactForce& cf, double crj, double ratio) {
  out.fx[m] = cf.force.x;
  out.fy[m] = cf.force.y;
  out.fz[m] = cf.force.z;
  out.tx[m] = cf.torque.x;
  out.ty[m] = cf.torque.y;
  out.tz[m] = cf.torque.z;
  out.ex[m] = cf.en_x_ft.x;
  out.ey[m] = cf.en_x_ft.y;
  out.ez[m] = cf.en_x_ft.z;
  out.crj[m] = crj;
  out.ratio[m] = ratio;
}

// The switches are template arguments so that the loop body has no branch left (a SIMD loop needs none; the
// law itself selects between finished values, contact/contact_law.hpp).
template <class Normal, bool kRolling, bool kShearUpdate, bool kLimitForce>
void evaluate_pair_lanes(PairBatch& b, double dt) {
  using Law = ContactLaw<Normal>;
  using Shear = typename Law::Tangential::History;
  using Roll = typename Law::Rolling::History;
  const std::size_t n = b.size();
  const LawInputs in = law_inputs(b);
  const LawOutputs out = law_outputs(b);
  const auto shear = b.history_fields<typename Law::Tangential>();
  const auto roll = b.history_fields<typename Law::Rolling>();
  // The fields never overlap (disjoint ranges of one allocation): ivdep tells GCC so, and -O3 vectorizes the
  // loop. (Not "omp simd": it turns the law's struct temporaries into per-lane arrays and gives up.)
  GRAINFLOW_IVDEP
  for (std::size_t m = 0; m < n; ++m) {
    double crj;
    const ContactGeometry geo = pair_geometry(in, m, crj);
    double law[Law::kConstantCount];
    for (std::size_t f = 0; f < Law::kConstantCount; ++f) law[f] = in.law[f][m];
    Shear h = load_history<Shear>(shear, m);
    Roll hr;
    if constexpr (kRolling) hr = load_history<Roll>(roll, m);
    const ContactForce cf = Law::template evaluate<kRolling>(law, geo, dt, kLimitForce, kShearUpdate, h, &hr);
    store_history(shear, m, h);
    if constexpr (kRolling) store_history(roll, m, hr);
    store_law_outputs(out, m, cf, crj, geo.deltan / (in.ri[m] + in.rj[m]));
  }
}

template <class Normal, bool kRolling>
void evaluate_pair_lanes(PairBatch& b, double dt, bool limit_force, bool shear_update) {
  if (shear_update) {
    if (limit_force)
      evaluate_pair_lanes<Normal, kRolling, true, true>(b, dt);
    else
      evaluate_pair_lanes<Normal, kRolling, true, false>(b, dt);
  } else {
    if (limit_force)
      evaluate_pair_lanes<Normal, kRolling, false, true>(b, dt);
    else
      evaluate_pair_lanes<Normal, kRolling, false, false>(b, dt);
  }
}

}  // namespace

namespace {

// The gathers of gather_pair_fields, one short loop each: each keeps its few pointers in registers (one loop
// over all 30 arrays spilled them). Flat loops over the pairs (a row's values re-read per pair, from L1): no
// per-row loop with a data-dependent trip count.

template <bool kPeriodic>
void gather_separations(PairBatch& b, const GrainArrays& g, double period) {
  const std::size_t np = b.size();
  const std::uint32_t* __restrict const bi = b.row();
  const std::uint32_t* __restrict const bj = b.partner();
  const double* __restrict const x = g.x;
  const double* __restrict const y = g.y;
  const double* __restrict const z = g.z;
  double* __restrict const dx = b.field(PairBatch::kDx);
  double* __restrict const dy = b.field(PairBatch::kDy);
  double* __restrict const dz = b.field(PairBatch::kDz);
  double* __restrict const rsq = b.field(PairBatch::kRsq);
  GRAINFLOW_IVDEP
  for (std::size_t m = 0; m < np; ++m) {
    const std::uint32_t i = bi[m], j = bj[m];
    // The distance test's operations (force_loop/pair_collect.cpp, pass 1a): the same values.
    const double ex = x[i] - x[j];
    const double ey = kPeriodic ? minimum_image(y[i] - y[j], period) : y[i] - y[j];
    const double ez = z[i] - z[j];
    dx[m] = ex;
    dy[m] = ey;
    dz[m] = ez;
    rsq[m] = ex * ex + ey * ey + ez * ez;
  }
}

void gather_sizes(PairBatch& b, const GrainArrays& g) {
  const std::size_t np = b.size();
  const std::uint32_t* __restrict const bi = b.row();
  const std::uint32_t* __restrict const bj = b.partner();
  const double* __restrict const rad = g.radius;
  const double* __restrict const mass = g.mass;
  double* __restrict const ri = b.field(PairBatch::kRi);
  double* __restrict const rj = b.field(PairBatch::kRj);
  double* __restrict const mi = b.field(PairBatch::kMi);
  double* __restrict const mj = b.field(PairBatch::kMj);
  GRAINFLOW_IVDEP
  for (std::size_t m = 0; m < np; ++m) {
    const std::uint32_t i = bi[m], j = bj[m];
    ri[m] = rad[i];
    rj[m] = rad[j];
    mi[m] = mass[i];
    mj[m] = mass[j];
  }
}

void gather_relative_velocities(PairBatch& b, const GrainArrays& g) {
  const std::size_t np = b.size();
  const std::uint32_t* __restrict const bi = b.row();
  const std::uint32_t* __restrict const bj = b.partner();
  const double* __restrict const vx = g.vx;
  const double* __restrict const vy = g.vy;
  const double* __restrict const vz = g.vz;
  double* __restrict const rx = b.field(PairBatch::kVrx);
  double* __restrict const ry = b.field(PairBatch::kVry);
  double* __restrict const rz = b.field(PairBatch::kVrz);
  GRAINFLOW_IVDEP
  for (std::size_t m = 0; m < np; ++m) {
    const std::uint32_t i = bi[m], j = bj[m];
    rx[m] = vx[i] - vx[j];
    ry[m] = vy[i] - vy[j];
    rz[m] = vz[i] - vz[j];
  }
}

void gather_spins(PairBatch& b, const GrainArrays& g) {
  const std::size_t np = b.size();
  const std::uint32_t* __restrict const bi = b.row();
  const std::uint32_t* __restrict const bj = b.partner();
  const double* __restrict const wx = g.wx;
  const double* __restrict const wy = g.wy;
  const double* __restrict const wz = g.wz;
  double* __restrict const wix = b.field(PairBatch::kWix);
  double* __restrict const wiy = b.field(PairBatch::kWiy);
  double* __restrict const wiz = b.field(PairBatch::kWiz);
  double* __restrict const wjx = b.field(PairBatch::kWjx);
  double* __restrict const wjy = b.field(PairBatch::kWjy);
  double* __restrict const wjz = b.field(PairBatch::kWjz);
  GRAINFLOW_IVDEP
  for (std::size_t m = 0; m < np; ++m) {
    const std::uint32_t i = bi[m], j = bj[m];
    wix[m] = wx[i];
    wiy[m] = wy[i];
    wiz[m] = wz[i];
    wjx[m] = wx[j];
    wjy[m] = wy[j];
    wjz[m] = wz[j];
  }
}

// One part's history of each pair from the part's array (entry() indexes it), in one loop of SIMD gathers
// (the values C a pack of constants, read by value<C>(): with a run-time inner loop, or through values(),
// GCC does not vectorize it).
template <class Part, std::size_t... C>
void gather_part_history(PairBatch& b, const typename Part::History* __restrict const h,
                         std::index_sequence<C...>) {
  const std::size_t np = b.size();
  const std::uint32_t* __restrict const bk = b.entry();
  const auto dst = b.history_fields<Part>();
  GRAINFLOW_IVDEP
  for (std::size_t m = 0; m < np; ++m) {
    const typename Part::History& e = h[bk[m]];
    ((dst[C][m] = e.template value<C>()), ...);
  }
}

void gather_histories(PairBatch& b, HistoryView histories) {
#define GRAINFLOW_GATHER_PART_HISTORY(Part, member) \
  if (histories.member != nullptr)                  \
    gather_part_history<Part>(b, histories.member, std::make_index_sequence<Part::History::kSize>{});
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_GATHER_PART_HISTORY)
#undef GRAINFLOW_GATHER_PART_HISTORY
}

}  // namespace

template <bool kPeriodic>
void gather_pair_fields(PairBatch& b, const GrainArrays& g, double period, const ShearHistory* shear,
                        const RollHistory* roll) {
  gather_separations<kPeriodic>(b, g, period);
  gather_sizes(b, g);
  gather_relative_velocities(b, g);
  gather_spins(b, g);
  gather_histories(b, HistoryView{shear, roll});
}

template void gather_pair_fields<true>(PairBatch&, const GrainArrays&, double, const ShearHistory*,
                                       const RollHistory*);
template void gather_pair_fields<false>(PairBatch&, const GrainArrays&, double, const ShearHistory*,
                                        const RollHistory*);

void load_pair_constants(PairBatch& b, const PairTable& table, const std::uint16_t* type) {
  if (table.types() == 1) {
    b.fill_uniform_constants(table.grain(0, 0));
    return;
  }
  const std::uint32_t* const brow = b.row();
  const std::uint32_t* const bj = b.partner();
  double* law[kMaxLawConstants];
  for (std::size_t f = 0; f < kMaxLawConstants; ++f)
    law[f] = b.field(static_cast<PairBatch::Field>(PairBatch::kLaw0 + f));
  for (std::size_t m = 0, me = b.size(); m < me; ++m) {
    const PairConstants& pc = table.grain(type[brow[m]], type[bj[m]]);
    for (std::size_t f = 0; f < kMaxLawConstants; ++f) law[f][m] = pc.law[f];
  }
}

template <class Normal>
void evaluate_pair_batch(PairBatch& b, double dt, bool rolling, bool limit_force, bool shear_update) {
  if (rolling)
    evaluate_pair_lanes<Normal, true>(b, dt, limit_force, shear_update);
  else
    evaluate_pair_lanes<Normal, false>(b, dt, limit_force, shear_update);
}

#define GRAINFLOW_INSTANTIATE_BATCH(e, part) \
  template void evaluate_pair_batch<part>(PairBatch&, double, bool, bool, bool);
GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_INSTANTIATE_BATCH)
#undef GRAINFLOW_INSTANTIATE_BATCH

}  // namespace grainflow::dem
