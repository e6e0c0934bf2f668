#include "grainflow/solver/dem/pair_batch.hpp"

#include <cmath>

#include "grainflow/solver/dem/contact/contact_law.hpp"
#include "grainflow/solver/dem/contact/normal_models.hpp"
#include "grainflow/solver/dem/loop_hints.hpp"
#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem {
namespace {

// The switches are template arguments so that the loop body has no branch left (a SIMD loop needs none; the
// law itself selects between finished values, contact/contact_law.hpp).
template <class Normal, bool kRolling, bool kShearUpdate, bool kLimitForce>
void evaluate_pair_lanes(PairBatch& b, double dt) {
  const std::size_t n = b.size();
  const double* dx = b.field(PairBatch::kDx);
  const double* dy = b.field(PairBatch::kDy);
  const double* dz = b.field(PairBatch::kDz);
  const double* rsq = b.field(PairBatch::kRsq);
  const double* ri = b.field(PairBatch::kRi);
  const double* rj = b.field(PairBatch::kRj);
  const double* mi = b.field(PairBatch::kMi);
  const double* mj = b.field(PairBatch::kMj);
  const double* vrx = b.field(PairBatch::kVrx);
  const double* vry = b.field(PairBatch::kVry);
  const double* vrz = b.field(PairBatch::kVrz);
  const double* wix = b.field(PairBatch::kWix);
  const double* wiy = b.field(PairBatch::kWiy);
  const double* wiz = b.field(PairBatch::kWiz);
  const double* wjx = b.field(PairBatch::kWjx);
  const double* wjy = b.field(PairBatch::kWjy);
  const double* wjz = b.field(PairBatch::kWjz);
  using Law = ContactLaw<Normal>;
  const double* law_field[kMaxLawConstants];
  for (std::size_t f = 0; f < kMaxLawConstants; ++f)
    law_field[f] = b.field(static_cast<PairBatch::Field>(PairBatch::kLaw0 + f));
  double* s0 = b.field(PairBatch::kS0);
  double* s1 = b.field(PairBatch::kS1);
  double* s2 = b.field(PairBatch::kS2);
  double* m0 = b.field(PairBatch::kM0);
  double* m1 = b.field(PairBatch::kM1);
  double* m2 = b.field(PairBatch::kM2);
  double* fx = b.field(PairBatch::kFx);
  double* fy = b.field(PairBatch::kFy);
  double* fz = b.field(PairBatch::kFz);
  double* tx = b.field(PairBatch::kTx);
  double* ty = b.field(PairBatch::kTy);
  double* tz = b.field(PairBatch::kTz);
  double* ex = b.field(PairBatch::kEx);
  double* ey = b.field(PairBatch::kEy);
  double* ez = b.field(PairBatch::kEz);
  double* crj_out = b.field(PairBatch::kCrj);
  double* ratio = b.field(PairBatch::kRatio);
  // The fields never overlap (disjoint ranges of one allocation): ivdep tells GCC so, and -O3 vectorizes the
  // loop. (Not "omp simd": it turns the law's struct temporaries into per-lane arrays and gives up.)
  GRAINFLOW_IVDEP
  for (std::size_t m = 0; m < n; ++m) {
    const double r = std::sqrt(rsq[m]);
    const double rinv = 1.0 / r;
    const double radsum = ri[m] + rj[m];
    ContactGeometry geo;
    geo.en = {dx[m] * rinv, dy[m] * rinv, dz[m] * rinv};
    geo.deltan = radsum - r;
    geo.reff = ri[m] * rj[m] / radsum;
    geo.meff = mi[m] * mj[m] / (mi[m] + mj[m]);
    geo.cri = ri[m] - 0.5 * geo.deltan;
    const double crj = rj[m] - 0.5 * geo.deltan;
    const Vec3 wi{wix[m], wiy[m], wiz[m]};
    const Vec3 wj{wjx[m], wjy[m], wjz[m]};
    geo.vr = {vrx[m], vry[m], vrz[m]};
    geo.w_lever = geo.cri * wi + crj * wj;
    geo.w_roll = wi - wj;
    double law[Law::kConstantCount];
    for (std::size_t f = 0; f < Law::kConstantCount; ++f) law[f] = law_field[f][m];
    ShearHistory h;
    h.shear[0] = s0[m];
    h.shear[1] = s1[m];
    h.shear[2] = s2[m];
    RollHistory hr;
    if constexpr (kRolling) {
      hr.roll[0] = m0[m];
      hr.roll[1] = m1[m];
      hr.roll[2] = m2[m];
    }
    const ContactForce cf = Law::template evaluate<kRolling>(law, geo, dt, kLimitForce, kShearUpdate, h, &hr);
    s0[m] = h.shear[0];
    s1[m] = h.shear[1];
    s2[m] = h.shear[2];
    if constexpr (kRolling) {
      m0[m] = hr.roll[0];
      m1[m] = hr.roll[1];
      m2[m] = hr.roll[2];
    }
    fx[m] = cf.force.x;
    fy[m] = cf.force.y;
    fz[m] = cf.force.z;
    tx[m] = cf.torque.x;
    ty[m] = cf.torque.y;
    tz[m] = cf.torque.z;
    ex[m] = cf.en_x_ft.x;
    ey[m] = cf.en_x_ft.y;
    ez[m] = cf.en_x_ft.z;
    crj_out[m] = crj;
    ratio[m] = geo.deltan / radsum;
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

void gather_histories(PairBatch& b, const ShearHistory* shear, const RollHistory* roll) {
  const std::size_t np = b.size();
  const std::uint32_t* __restrict const bk = b.entry();
  {
    const ShearHistory* __restrict const h = shear;
    double* __restrict const s0 = b.field(PairBatch::kS0);
    double* __restrict const s1 = b.field(PairBatch::kS1);
    double* __restrict const s2 = b.field(PairBatch::kS2);
    GRAINFLOW_IVDEP
    for (std::size_t m = 0; m < np; ++m) {
      const ShearHistory& e = h[bk[m]];
      s0[m] = e.shear[0];
      s1[m] = e.shear[1];
      s2[m] = e.shear[2];
    }
  }
  if (roll != nullptr) {
    const RollHistory* __restrict const h = roll;
    double* __restrict const m0 = b.field(PairBatch::kM0);
    double* __restrict const m1 = b.field(PairBatch::kM1);
    double* __restrict const m2 = b.field(PairBatch::kM2);
    GRAINFLOW_IVDEP
    for (std::size_t m = 0; m < np; ++m) {
      const RollHistory& e = h[bk[m]];
      m0[m] = e.roll[0];
      m1[m] = e.roll[1];
      m2[m] = e.roll[2];
    }
  }
}

}  // namespace

template <bool kPeriodic>
void gather_pair_fields(PairBatch& b, const GrainArrays& g, double period, const ShearHistory* shear,
                        const RollHistory* roll) {
  gather_separations<kPeriodic>(b, g, period);
  gather_sizes(b, g);
  gather_relative_velocities(b, g);
  gather_spins(b, g);
  gather_histories(b, shear, roll);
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
