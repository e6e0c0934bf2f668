// The batched contact law (pair_batch.cpp, SIMD lanes with the solver's compile flags) against the scalar law
// (hertz_mindlin.hpp, compiled here in this test's own flags), pair by pair and bit for bit: the engine's
// results stay those of the one-pass loop only if the two agree exactly (docs/dem.md, "Force loop").
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/hertz_mindlin.hpp"
#include "grainflow/solver/dem/pair_batch.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

struct RandomPair {
  Vec3 d, vr, wi, wj;
  double ri, rj, mi, mj;
  ShearHistory shear;
  RollHistory roll;
};

// Pairs that cover every branch of the law: overlaps from 1e-6 to 5 % of d, approaching and separating (the
// tensile end of a contact), springs from zero to far past the Coulomb cap, rolling torques from zero to far
// past their cap, polydisperse radii.
std::vector<RandomPair> random_pairs(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  std::vector<RandomPair> out(n);
  for (std::size_t q = 0; q < n; ++q) {
    RandomPair& p = out[q];
    p.ri = 4e-4 * (1.0 + 0.3 * u(rng));
    p.rj = 4e-4 * (1.0 + 0.3 * u(rng));
    p.mi = 2500.0 * 4.0 / 3.0 * M_PI * p.ri * p.ri * p.ri;
    p.mj = 2500.0 * 4.0 / 3.0 * M_PI * p.rj * p.rj * p.rj;
    const Vec3 dir{u(rng), u(rng), u(rng)};
    const double overlap = (p.ri + p.rj) * std::pow(10.0, -6.0 + 4.7 * u01(rng));
    const double dist = p.ri + p.rj - overlap;
    p.d = (dist / norm(dir)) * dir;
    p.vr = {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
    p.wi = {500.0 * u(rng), 500.0 * u(rng), 500.0 * u(rng)};
    p.wj = {500.0 * u(rng), 500.0 * u(rng), 500.0 * u(rng)};
    const double sscale = q % 4 == 0 ? 0.0 : overlap * std::pow(10.0, -3.0 + 4.0 * u01(rng));
    for (double& s : p.shear.shear) s = sscale * u(rng);
    const double rscale = q % 5 == 0 ? 0.0 : 1e-6 * std::pow(10.0, -4.0 + 5.0 * u01(rng));
    for (double& m : p.roll.roll) m = rscale * u(rng);
  }
  return out;
}

// Runs the pairs through both and counts the outcomes seen (so that the test shows it met every branch).
template <class Normal = HertzNormal>
void expect_batch_matches_scalar(bool rolling, bool limit_force, bool shear_update) {
  MaterialSet set = glass_set(0.6, 0.4, 0.4, 0.2);
  set.normal_model = *parse_normal_model(Normal::kName);
  set.characteristic_velocity = 0.3;
  const PairConstants pc = PairTable(set).grain(0, 0);
  const double dt = 2e-6;
  const std::vector<RandomPair> pairs = random_pairs(1001, 42);  // odd: the SIMD loop's tail runs too

  PairBatch b(pairs.size());
  b.fill_uniform_constants(pc);
  for (std::size_t m = 0; m < pairs.size(); ++m) {
    const RandomPair& p = pairs[m];
    b.field(PairBatch::kDx)[m] = p.d.x;
    b.field(PairBatch::kDy)[m] = p.d.y;
    b.field(PairBatch::kDz)[m] = p.d.z;
    b.field(PairBatch::kRsq)[m] = dot(p.d, p.d);
    b.field(PairBatch::kRi)[m] = p.ri;
    b.field(PairBatch::kRj)[m] = p.rj;
    b.field(PairBatch::kMi)[m] = p.mi;
    b.field(PairBatch::kMj)[m] = p.mj;
    b.field(PairBatch::kVrx)[m] = p.vr.x;
    b.field(PairBatch::kVry)[m] = p.vr.y;
    b.field(PairBatch::kVrz)[m] = p.vr.z;
    b.field(PairBatch::kWix)[m] = p.wi.x;
    b.field(PairBatch::kWiy)[m] = p.wi.y;
    b.field(PairBatch::kWiz)[m] = p.wi.z;
    b.field(PairBatch::kWjx)[m] = p.wj.x;
    b.field(PairBatch::kWjy)[m] = p.wj.y;
    b.field(PairBatch::kWjz)[m] = p.wj.z;
    for (std::size_t c = 0; c < ShearHistory::kSize; ++c)
      b.field(PairBatch::history_field<MindlinTangential>(c))[m] = p.shear.shear[c];
    for (std::size_t c = 0; c < RollHistory::kSize; ++c)
      b.field(PairBatch::history_field<Epsd2Rolling>(c))[m] = p.roll.roll[c];
  }
  b.set_size(pairs.size());
  evaluate_pair_batch<Normal>(b, dt, rolling, limit_force, shear_update);

  std::size_t sliding = 0, sticking = 0, tensile = 0, roll_capped = 0, mismatches = 0;
  for (std::size_t m = 0; m < pairs.size(); ++m) {
    const RandomPair& p = pairs[m];
    // The geometry exactly as the one-pass force loop built it before the batch existed.
    const double rsq = dot(p.d, p.d);
    const double r = std::sqrt(rsq);
    const double rinv = 1.0 / r;
    const double radsum = p.ri + p.rj;
    ContactGeometry geo;
    geo.en = {p.d.x * rinv, p.d.y * rinv, p.d.z * rinv};
    geo.deltan = radsum - r;
    geo.reff = p.ri * p.rj / radsum;
    geo.meff = p.mi * p.mj / (p.mi + p.mj);
    geo.cri = p.ri - 0.5 * geo.deltan;
    const double crj = p.rj - 0.5 * geo.deltan;
    geo.vr = p.vr;
    geo.w_lever = geo.cri * p.wi + crj * p.wj;
    geo.w_roll = p.wi - p.wj;
    ShearHistory sh = p.shear;
    RollHistory rh = p.roll;
    const double spring_before =
        std::sqrt(dot({sh.shear[0], sh.shear[1], sh.shear[2]}, {sh.shear[0], sh.shear[1], sh.shear[2]}));
    const ContactForce cf =
        rolling ? contact_force<Normal, true>(pc, geo, dt, limit_force, shear_update, sh, &rh)
                : contact_force<Normal, false>(pc, geo, dt, limit_force, shear_update, sh, nullptr);
    const double ft = norm(cf.force - cf.fn * geo.en);
    if (std::fabs(ft - pc.friction * std::fabs(cf.fn)) <= 1e-9 * std::fabs(cf.fn) && spring_before > 0.0)
      ++sliding;
    else
      ++sticking;
    if (cf.fn < 0.0) ++tensile;
    if (rolling && norm({rh.roll[0], rh.roll[1], rh.roll[2]}) <
                       norm({p.roll.roll[0], p.roll.roll[1], p.roll.roll[2]}) * (1.0 - 1e-9))
      ++roll_capped;
    const double expected[] = {cf.force.x,          cf.force.y,   cf.force.z,   cf.torque.x,  cf.torque.y,
                               cf.torque.z,         cf.en_x_ft.x, cf.en_x_ft.y, cf.en_x_ft.z, crj,
                               geo.deltan / radsum, sh.shear[0],  sh.shear[1],  sh.shear[2]};
    const PairBatch::Field fields[] = {PairBatch::kFx,
                                       PairBatch::kFy,
                                       PairBatch::kFz,
                                       PairBatch::kTx,
                                       PairBatch::kTy,
                                       PairBatch::kTz,
                                       PairBatch::kEx,
                                       PairBatch::kEy,
                                       PairBatch::kEz,
                                       PairBatch::kCrj,
                                       PairBatch::kRatio,
                                       PairBatch::history_field<MindlinTangential>(0),
                                       PairBatch::history_field<MindlinTangential>(1),
                                       PairBatch::history_field<MindlinTangential>(2)};
    for (std::size_t f = 0; f < std::size(fields); ++f)
      if (!same_bits(b.field(fields[f])[m], expected[f])) ++mismatches;
    if (rolling) {
      for (std::size_t c = 0; c < 3; ++c)
        if (!same_bits(b.field(PairBatch::history_field<Epsd2Rolling>(c))[m], rh.roll[c])) ++mismatches;
    }
  }
  EXPECT_EQ(mismatches, 0U);
  // The pairs met both Coulomb outcomes, tensile normal forces (unless clamped) and, with rolling, the cap.
  EXPECT_GT(sliding, 50U);
  EXPECT_GT(sticking, 50U);
  if (limit_force) {
    EXPECT_EQ(tensile, 0U);
  } else {
    EXPECT_GT(tensile, 10U);
  }
  if (rolling) {
    EXPECT_GT(roll_capped, 50U);
  }
}

}  // namespace

TEST(PairBatch, MatchesTheScalarLawBitForBit) {
  expect_batch_matches_scalar(false, false, true);
}

// The same for the law composed with the linear spring (hooke_normal.hpp): its lanes (std::pow per contact)
// give the scalar law's bits too.
TEST(PairBatch, MatchesTheScalarLawBitForBitWithTheLinearSpring) {
  expect_batch_matches_scalar<HookeNormal>(false, false, true);
  expect_batch_matches_scalar<HookeNormal>(true, true, true);
}

TEST(PairBatch, MatchesTheScalarLawBitForBitWithRollingFriction) {
  expect_batch_matches_scalar(true, false, true);
}

TEST(PairBatch, MatchesTheScalarLawBitForBitWithTheNormalForceClampedAndNoShearUpdate) {
  expect_batch_matches_scalar(true, true, false);
  expect_batch_matches_scalar(false, true, false);
}

TEST(PairBatch, GrowsAndKeepsItsUniformConstantsOnlyWhileValid) {
  PairBatch b(4);
  EXPECT_EQ(b.capacity(), 4U);
  constexpr std::size_t kMu = ContactLaw<HertzNormal>::kTangentialOffset;  // the friction constant
  const auto mu_field = static_cast<PairBatch::Field>(PairBatch::kLaw0 + kMu);
  PairConstants pc;
  pc.law[0] = 1.0;
  pc.law[kMu] = 0.4;
  b.fill_uniform_constants(pc);
  EXPECT_EQ(b.field(PairBatch::kLaw0)[3], 1.0);
  b.reserve(10);  // a longer row: the block grows, the constants must be filled again
  EXPECT_EQ(b.capacity(), 10U);
  b.fill_uniform_constants(pc);
  EXPECT_EQ(b.field(PairBatch::kLaw0)[9], 1.0);
  EXPECT_EQ(b.field(mu_field)[9], 0.4);
  pc.law[kMu] = 0.2;  // other materials: refilled
  b.fill_uniform_constants(pc);
  EXPECT_EQ(b.field(mu_field)[0], 0.2);
}
