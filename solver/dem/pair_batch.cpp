#include "grainflow/solver/dem/pair_batch.hpp"

#include <cmath>

#include "grainflow/solver/dem/hertz_mindlin.hpp"

namespace grainflow::dem {
namespace {

// The switches are template arguments so that the loop body has no branch left (a SIMD loop needs none; the
// law itself selects between finished values, hertz_mindlin.hpp).
template <bool kRolling, bool kShearUpdate, bool kLimitForce>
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
  const double* kn = b.field(PairBatch::kKn);
  const double* kt = b.field(PairBatch::kKt);
  const double* gn = b.field(PairBatch::kGn);
  const double* gt = b.field(PairBatch::kGt);
  const double* mu = b.field(PairBatch::kMu);
  const double* mur = b.field(PairBatch::kMuRoll);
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
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC ivdep
#endif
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
    PairConstants pc;
    pc.kn_coef = kn[m];
    pc.kt_coef = kt[m];
    pc.gn_coef = gn[m];
    pc.gt_coef = gt[m];
    pc.friction = mu[m];
    pc.rolling_friction = mur[m];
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
    const ContactForce cf = hertz_history<kRolling>(pc, geo, dt, kLimitForce, kShearUpdate, h, &hr);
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

template <bool kRolling>
void evaluate_pair_lanes(PairBatch& b, double dt, bool limit_force, bool shear_update) {
  if (shear_update) {
    if (limit_force)
      evaluate_pair_lanes<kRolling, true, true>(b, dt);
    else
      evaluate_pair_lanes<kRolling, true, false>(b, dt);
  } else {
    if (limit_force)
      evaluate_pair_lanes<kRolling, false, true>(b, dt);
    else
      evaluate_pair_lanes<kRolling, false, false>(b, dt);
  }
}

}  // namespace

void evaluate_pair_batch(PairBatch& b, double dt, bool rolling, bool limit_force, bool shear_update) {
  if (rolling)
    evaluate_pair_lanes<true>(b, dt, limit_force, shear_update);
  else
    evaluate_pair_lanes<false>(b, dt, limit_force, shear_update);
}

}  // namespace grainflow::dem
