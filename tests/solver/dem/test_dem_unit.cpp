// Unit tests: pair constants, neighbour list vs brute force, contact history across rebuilds and
// reordering, periodic wrap, the gate, lost-particle events and pre-flight checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "dem_test_util.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

TEST(DemPairConstants, MatchHandComputedLiggghtsMixing) {
  const MaterialSet set = glass_set(0.9, 0.4, 0.3, 0.1);
  const PairTable t(set);
  const PairConstants& c = t.grain(0, 0);
  // Y* = 1/(2 (1-nu^2)/Y) = Y / (2 (1 - 0.2025))
  EXPECT_NEAR(c.y_eff, 5e7 / (2.0 * (1.0 - 0.45 * 0.45)), 1e-6);
  // G* = 1/(2 * 2(2-nu)(1+nu)/Y)
  EXPECT_NEAR(c.g_eff, 5e7 / (4.0 * 1.55 * 1.45), 1e-6);
  const double beta = std::log(0.9) / std::sqrt(std::log(0.9) * std::log(0.9) + M_PI * M_PI);
  EXPECT_DOUBLE_EQ(c.beta, beta);
  EXPECT_DOUBLE_EQ(c.law[HertzNormal::kKn], 4.0 / 3.0 * c.y_eff);
  EXPECT_DOUBLE_EQ(c.law[HertzNormal::kKt], 8.0 * c.g_eff);
  EXPECT_DOUBLE_EQ(c.law[HertzNormal::kGn], -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * c.y_eff));
  EXPECT_GT(c.law[HertzNormal::kGn], 0.0);
  EXPECT_DOUBLE_EQ(c.friction, 0.4);
  EXPECT_DOUBLE_EQ(t.wall(0).friction, 0.3);
  EXPECT_DOUBLE_EQ(t.wall(0).rolling_friction, 0.1);
  EXPECT_TRUE(t.any_rolling_friction());
  // e = 1: no damping
  EXPECT_EQ(make_pair_constants(glass(), glass(), Interaction{1.0, 0.4, 0.0}).law[HertzNormal::kGn], 0.0);
}

TEST(DemPairConstants, InvalidMaterialsAreRejectedWithTheirName) {
  MaterialSet set = glass_set();
  set.grains[0].poisson_ratio = 0.7;
  try {
    set.validate();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Poisson"), std::string::npos) << e.what();
  }
  set = glass_set(1.5);
  EXPECT_THROW(set.validate(), std::invalid_argument);
}

namespace {
// A slab periodic in y, 4 mm wide and 10 mm tall.
TankConfig periodic_slab(double length) {
  TankConfig tank;
  tank.length = length;
  tank.width = 0.004;
  tank.height = 0.01;
  tank.periodic_y = true;
  return tank;
}
}  // namespace

TEST(DemNeighborList, MatchesBruteForceWithPeriodicY) {
  const TankConfig tank = periodic_slab(0.01);
  ParticleStore p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0.0, tank.length), uy(0.0, tank.width), uz(0.0, tank.height),
      ur(3e-4, 5e-4);
  for (std::uint32_t i = 0; i < 800; ++i) p.add(i, {ux(rng), uy(rng), uz(rng)}, ur(rng), 2500.0);
  const double skin = 2e-4;
  const CellGrid grid(tank, 2 * 5e-4 + skin);
  for (int threads : {1, 2}) {
    NeighborList nl;
    nl.build(p, tank, grid, skin, threads);
    std::size_t total = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::set<std::uint32_t> got;
      for (auto k = nl.begin(i); k < nl.end(i); ++k) got.insert(nl.neighbor(k));
      EXPECT_EQ(got.size(), nl.end(i) - nl.begin(i)) << "duplicate entry";
      std::set<std::uint32_t> want;
      for (std::size_t j = i + 1; j < p.size(); ++j) {  // half list: a pair in its lower slot's row
        const double dx = p.x[i] - p.x[j], dy = minimum_image(p.y[i] - p.y[j], tank.width),
                     dz = p.z[i] - p.z[j];
        const double c = p.radius[i] + p.radius[j] + skin;
        if (dx * dx + dy * dy + dz * dz < c * c) want.insert(static_cast<std::uint32_t>(j));
      }
      EXPECT_EQ(got, want) << "particle " << i;
      total += want.size();
      for (const std::uint32_t j : got) EXPECT_LT(j - i, nl.chunk_rows()) << "partner beyond the next chunk";
    }
    EXPECT_EQ(nl.entries(), total);
    EXPECT_GT(total, 0u);
  }
}

// Chunks on the cell grid's x slices: with the rows in cell order, chunk c is exactly the rows of slice
// s0 + c (s0 even), and every partner lies in its row's chunk or the next one; rows out of cell order fall
// back to runs of chunk_rows() rows.
TEST(DemNeighborList, ChunksOnCellSlicesFollowTheSlicesOfSortedRows) {
  const TankConfig tank = periodic_slab(0.02);
  ParticleStore p;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0.003, 0.017), uy(0.0, 0.004), uz(0.0, 0.01), ur(3e-4, 5e-4);
  for (std::uint32_t i = 0; i < 1500; ++i) p.add(i, {ux(rng), uy(rng), uz(rng)}, ur(rng), 2500.0);
  const double skin = 2e-4;
  const CellGrid grid(tank, 2 * 5e-4 + skin);
  p.permute(grid.sorted_order(p));
  NeighborList nl;
  nl.set_chunks_on_cell_slices(true);
  nl.build(p, tank, grid, skin, 2);
  ASSERT_TRUE(nl.chunks_follow_slices());
  const int s0 = grid.slice_of(p.x[0]) / 2 * 2;
  EXPECT_EQ(nl.chunks(), static_cast<std::size_t>(grid.slice_of(p.x[p.size() - 1]) - s0 + 1));
  EXPECT_GT(nl.chunks(), 8U);
  std::vector<std::size_t> chunk_of(p.size());
  for (std::size_t c = 0; c < nl.chunks(); ++c)
    for (std::uint32_t i = nl.chunk_begin(c); i < nl.chunk_begin(c + 1); ++i) {
      chunk_of[i] = c;
      EXPECT_EQ(grid.slice_of(p.x[i]), s0 + static_cast<int>(c)) << "row " << i;
    }
  EXPECT_EQ(nl.chunk_begin(nl.chunks()), p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t cj = chunk_of[nl.neighbor(k)];
      EXPECT_TRUE(cj == chunk_of[i] || cj == chunk_of[i] + 1) << "partner beyond the next chunk";
    }
  // Out of cell order: runs of chunk_rows() rows.
  std::vector<std::uint32_t> reversed(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) reversed[i] = static_cast<std::uint32_t>(p.size() - 1 - i);
  p.permute(reversed);
  NeighborList unsorted;
  unsorted.set_chunks_on_cell_slices(true);
  unsorted.build(p, tank, grid, skin, 1);
  EXPECT_FALSE(unsorted.chunks_follow_slices());
  for (std::size_t c = 0; c + 1 < unsorted.chunks(); ++c)
    EXPECT_EQ(unsorted.chunk_begin(c + 1) - unsorted.chunk_begin(c), unsorted.chunk_rows());
}

// The ghosts of a run on ranks (Engine::set_ghost_grains): the list leaves out exactly the pairs of two
// flagged grains, and the flags stay with their grains through the reorder of a rebuild.
TEST(DemNeighborList, PairsOfTwoGhostGrainsAreLeftOutAndTheFlagsFollowTheirGrains) {
  EngineConfig cfg = free_space(1e-6, 0.01);
  cfg.tank = periodic_slab(0.01);
  ParticleStore p;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(0.0, 0.01), uy(0.0, 0.004), uz(0.001, 0.009);
  for (std::uint32_t i = 0; i < 600; ++i) p.add(i, {ux(rng), uy(rng), uz(rng)}, 3e-4, 2500.0);
  using Pairs = std::set<std::pair<std::uint32_t, std::uint32_t>>;
  // The list's pairs by id, and every pair within r_i + r_j + skin (brute force; a step's positions are
  // those of its rebuild, the closing kick changing the velocities only).
  auto pairs_of = [](const Engine& e) {
    Pairs out;
    const ParticleStore& q = e.particles();
    for (std::size_t i = 0; i < q.size(); ++i)
      for (auto k = e.neighbors().begin(i); k < e.neighbors().end(i); ++k)
        out.insert(std::minmax(q.id[i], q.id[e.neighbors().neighbor(k)]));
    return out;
  };
  auto pairs_within_reach = [&](const Engine& e) {
    Pairs out;
    const ParticleStore& q = e.particles();
    for (std::size_t i = 0; i < q.size(); ++i)
      for (std::size_t j = i + 1; j < q.size(); ++j) {
        const double dx = q.x[i] - q.x[j], dy = minimum_image(q.y[i] - q.y[j], cfg.tank.width),
                     dz = q.z[i] - q.z[j], c = q.radius[i] + q.radius[j] + cfg.skin;
        if (dx * dx + dy * dy + dz * dz < c * c) out.insert(std::minmax(q.id[i], q.id[j]));
      }
    return out;
  };
  Engine some(cfg, glass_set(), p);
  std::set<std::uint32_t> ghost_ids;
  std::vector<std::uint8_t> flags(p.size());
  for (std::size_t s = 0; s < p.size(); ++s) {
    const ParticleStore& q = some.particles();
    flags[s] = q.x[s] < 0.003 || q.x[s] > 0.007 ? 1 : 0;  // two layers, as a box's ghosts on both sides
    if (flags[s]) ghost_ids.insert(q.id[s]);
  }
  EXPECT_THROW(some.set_ghost_grains(std::vector<std::uint8_t>(p.size() - 1, 0)), std::invalid_argument);
  some.set_ghost_grains(flags);
  for (int round = 0; round < 2; ++round) {  // each round: a forced rebuild with a reorder
    some.invalidate_neighbors();
    some.step();
    const Pairs full = pairs_within_reach(some), kept = pairs_of(some);
    std::size_t left_out = 0;
    for (const auto& [a, b] : full) {
      const bool both = ghost_ids.count(a) && ghost_ids.count(b);
      left_out += both ? 1 : 0;
      EXPECT_EQ(kept.count({a, b}), both ? 0U : 1U) << "pair " << a << ", " << b;
    }
    EXPECT_EQ(kept.size() + left_out, full.size());
    EXPECT_GT(left_out, 100U) << "the layers hold few pairs";
    const ParticleStore& q = some.particles();
    ASSERT_EQ(some.ghost_grains().size(), q.size());
    for (std::size_t s = 0; s < q.size(); ++s)
      EXPECT_EQ(some.ghost_grains()[s] != 0, ghost_ids.count(q.id[s]) == 1) << "slot " << s;
  }
  EXPECT_GT(some.stats().reorders, 0U);
}

TEST(DemNeighborList, SortedOrderIsAPermutationGroupedByCell) {
  TankConfig tank;
  tank.length = 0.01;
  tank.width = 0.004;
  tank.height = 0.01;
  ParticleStore p;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 0.004);
  for (std::uint32_t i = 0; i < 300; ++i) p.add(i, {2.5 * u(rng), u(rng), 2.5 * u(rng)}, 4e-4, 2500.0);
  const CellGrid grid(tank, 1e-3);
  const auto order = grid.sorted_order(p);
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::uint32_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
  for (std::size_t k = 1; k < order.size(); ++k)
    EXPECT_LE(grid.cell_of(p.x[order[k - 1]], p.y[order[k - 1]], p.z[order[k - 1]]),
              grid.cell_of(p.x[order[k]], p.y[order[k]], p.z[order[k]]));
}

namespace {
// Two grains pressed together by gravity on the floor, sheared sideways: a long-lived sticking contact.
Engine sheared_pair(bool rebuild_every_step, int steps) {
  EngineConfig cfg = free_space(2e-6, 0.02);
  cfg.gravity = {0.0, 0.0, -9.81};
  cfg.skin = 1e-3;  // with this skin the list would never need a rebuild
  cfg.reorder_every = 1;
  ParticleStore p;
  p.add(0, {0.0101, 0.01, 4e-4}, 4e-4, 2500.0);
  p.add(1, {0.0101, 0.01, 1.2e-3 - 5e-8}, 4e-4, 2500.0);  // ~ static overlap
  p.add(2, {0.0050, 0.01, 4e-4}, 4e-4, 2500.0);
  p.set_velocity(1, {0.01, 0.0, 0.0});
  Engine eng(cfg, glass_set(0.5, 0.4, 0.4), std::move(p));
  for (int s = 0; s < steps; ++s) {
    if (rebuild_every_step) eng.invalidate_neighbors();
    eng.step();
  }
  return eng;
}
}  // namespace

TEST(DemContactHistory, SurvivesRebuildsAndReorderingBitwise) {
  const Engine a = sheared_pair(false, 3000);
  const Engine b = sheared_pair(true, 3000);
  EXPECT_GT(b.stats().rebuilds, 3000u);
  EXPECT_GT(b.stats().reorders, 3000u);
  for (std::uint32_t id = 0; id < 3; ++id) {
    const std::size_t ia = a.particles().slot_of(id), ib = b.particles().slot_of(id);
    EXPECT_EQ(a.particles().x[ia], b.particles().x[ib]) << "id " << id;
    EXPECT_EQ(a.particles().z[ia], b.particles().z[ib]) << "id " << id;
    EXPECT_EQ(a.particles().wy[ia], b.particles().wy[ib]) << "id " << id;
  }
  // the pair is still touching with a non-zero tangential spring (held by the row of its lower slot)
  const NeighborList& nl = b.neighbors();
  const std::size_t s0 = b.particles().slot_of(0), s1 = b.particles().slot_of(1);
  const std::size_t row = std::min(s0, s1);
  bool found = false;
  for (auto k = nl.begin(row); k < nl.end(row); ++k)
    if (nl.neighbor(k) == std::max(s0, s1)) {
      found = true;
      EXPECT_NE(nl.history(k).shear[0], 0.0);
    }
  EXPECT_TRUE(found);
}

namespace {
// Grain 1 rests on grain 0 (on the floor) a few micrometres right of a cell boundary and slides off to the
// left: it crosses into the lower x cell, so a reorder puts it before grain 0 and the half list moves the
// pair from grain 0's row to grain 1's (neighbor_list.cpp, carry-over step 2: the springs are negated).
Engine pair_changing_rows(bool rebuild_every_step, int steps) {
  EngineConfig cfg = free_space(2e-6, 0.02);
  cfg.gravity = {0.0, 0.0, -9.81};
  cfg.skin = 1e-3;  // cutoff 1.8 mm: 11 cells of 1.818 mm along x; never a rebuild of its own
  cfg.reorder_every = 1;
  const double boundary = 5.0 * 0.02 / 11.0;
  ParticleStore p;
  p.add(0, {boundary + 4e-6, 0.01, 4e-4}, 4e-4, 2500.0);
  p.add(1, {boundary + 2e-6, 0.01, 1.2e-3 - 5e-8}, 4e-4, 2500.0);
  p.add(2, {0.0050, 0.01, 4e-4}, 4e-4, 2500.0);
  p.set_velocity(1, {-0.01, 0.0, 0.0});
  Engine eng(cfg, glass_set(0.5, 0.4, 0.4, 0.1), std::move(p));
  for (int s = 0; s < steps; ++s) {
    if (rebuild_every_step) eng.invalidate_neighbors();
    eng.step();
  }
  return eng;
}

// The entry of the pair (a, b), whichever row holds it, and whether that row is a's.
std::pair<ContactHistory, bool> pair_history(const Engine& e, std::uint32_t a, std::uint32_t b) {
  const NeighborList& nl = e.neighbors();
  const std::size_t sa = e.particles().slot_of(a), sb = e.particles().slot_of(b);
  const std::size_t row = std::min(sa, sb), other = std::max(sa, sb);
  for (auto k = nl.begin(row); k < nl.end(row); ++k)
    if (nl.neighbor(k) == other) return {nl.history(k), row == sa};
  ADD_FAILURE() << "pair (" << a << ", " << b << ") not in the list";
  return {ContactHistory{}, true};
}
}  // namespace

TEST(DemContactHistory, PairChangingRowsKeepsItsHistoryNegated) {
  const Engine a = pair_changing_rows(false, 1500);
  const Engine b = pair_changing_rows(true, 1500);
  ASSERT_EQ(a.stats().rebuilds, 1u);
  // the pair is held by grain 0's row in a (never rebuilt) and by grain 1's in b (after the reorder)
  const auto [ha, a_row0] = pair_history(a, 0, 1);
  const auto [hb, b_row0] = pair_history(b, 0, 1);
  ASSERT_TRUE(a_row0);
  ASSERT_FALSE(b_row0) << "grain 1 did not move into the lower cell: the test does not exercise a row change";
  EXPECT_NE(ha.shear[0], 0.0);
  EXPECT_NE(ha.roll[1], 0.0);
  // Exactly the negatives (the law is antisymmetric bit for bit: en, vr, the relative rotation change sign)
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(ha.shear[c], -hb.shear[c]) << c;
    EXPECT_EQ(ha.roll[c], -hb.roll[c]) << c;
  }
  // and the motion is the same, bitwise
  for (std::uint32_t id = 0; id < 3; ++id) {
    const std::size_t ia = a.particles().slot_of(id), ib = b.particles().slot_of(id);
    EXPECT_EQ(a.particles().x[ia], b.particles().x[ib]) << "id " << id;
    EXPECT_EQ(a.particles().z[ia], b.particles().z[ib]) << "id " << id;
    EXPECT_EQ(a.particles().wy[ia], b.particles().wy[ib]) << "id " << id;
  }
}

TEST(DemPeriodic, GrainWrapsAndCollidesAcrossTheBoundary) {
  EngineConfig cfg = free_space(1e-7, 0.01);
  cfg.tank.periodic_y = true;
  cfg.tank.width = 0.004;
  ParticleStore p;
  // grains at y = 0.5 mm and y = 3.5 mm: 1 mm apart through the periodic boundary, approaching through it
  p.add(0, {0.005, 0.0005, 0.005}, 4e-4, 2500.0);
  p.add(1, {0.005, 0.0035, 0.005}, 4e-4, 2500.0);
  p.set_velocity(0, {0.0, -0.5, 0.0});
  p.set_velocity(1, {0.0, 0.5, 0.0});
  Engine eng(cfg, glass_set(1.0, 0.0, 0.0), std::move(p));
  eng.run(6000);  // 0.6 ms: collide near y = 0 after 0.2 mm of travel each, then separate
  const ParticleStore& q = eng.particles();
  const std::size_t a = q.slot_of(0), b = q.slot_of(1);
  EXPECT_NEAR(q.vy[a], 0.5, 1e-6);  // elastic exchange of velocities
  EXPECT_NEAR(q.vy[b], -0.5, 1e-6);
  for (std::size_t i : {a, b}) {
    EXPECT_GE(q.y[i], 0.0);
    EXPECT_LT(q.y[i], cfg.tank.width);
  }
}

TEST(DemGate, FacesEdgeAndLift) {
  GateConfig gc{GateMode::lifting, 0.05, 0.002, 1.0, 0.0};
  const Gate g(gc);
  // grain against the upstream face
  auto c = g.contact({0.05 - 3e-4, 0.0, 0.01}, 4e-4, 0.0);
  ASSERT_TRUE(c);
  EXPECT_DOUBLE_EQ(c->normal.x, -1.0);
  EXPECT_NEAR(c->distance, 3e-4, 1e-15);
  // downstream face
  c = g.contact({0.052 + 1e-4, 0.0, 0.01}, 4e-4, 0.0);
  ASSERT_TRUE(c);
  EXPECT_DOUBLE_EQ(c->normal.x, 1.0);
  // after 5 ms the lower edge is at 5 mm; a grain under the plate touches the edge from below
  EXPECT_DOUBLE_EQ(g.bottom(0.005), 0.005);
  EXPECT_DOUBLE_EQ(g.velocity(0.005).z, 1.0);
  c = g.contact({0.051, 0.0, 0.005 - 3e-4}, 4e-4, 0.005);
  ASSERT_TRUE(c);
  EXPECT_DOUBLE_EQ(c->normal.z, -1.0);
  // corner: diagonal normal
  c = g.contact({0.05 - 2e-4, 0.0, 0.005 - 2e-4}, 4e-4, 0.005);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->normal.x, -std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(c->normal.z, -std::sqrt(0.5), 1e-12);
  // far away: nothing
  EXPECT_FALSE(g.contact({0.04, 0.0, 0.01}, 4e-4, 0.0));
  // instantaneous release and closed gate
  const Gate inst(GateConfig{GateMode::instant, 0.05, 0.002, 1.0, 0.001});
  EXPECT_TRUE(inst.present(0.0005));
  EXPECT_FALSE(inst.present(0.0015));
  const Gate closed(GateConfig{GateMode::closed, 0.05, 0.002, 1.0, 0.0});
  EXPECT_DOUBLE_EQ(closed.bottom(1.0), 0.0);
  EXPECT_DOUBLE_EQ(closed.velocity(1.0).z, 0.0);
}

TEST(DemGate, GrainBouncesOffTheClosedGate) {
  EngineConfig cfg = free_space(1e-7, 0.1);
  cfg.gate = GateConfig{GateMode::closed, 0.05, 0.002, 1.0, 0.0};
  ParticleStore p;
  p.add(0, {0.05 - 5e-4, 0.05, 0.01}, 4e-4, 2500.0);
  p.set_velocity(0, {0.5, 0.0, 0.0});
  Engine eng(cfg, glass_set(1.0, 0.0, 0.0), std::move(p));
  eng.run(4000);
  EXPECT_NEAR(eng.particles().vx[0], -0.5, 1e-6);
}

TEST(DemGate, LiftingGateDragsTouchingGrainUpward) {
  EngineConfig cfg = free_space(1e-6, 0.1);
  cfg.gravity = {0.0, 0.0, 0.0};
  cfg.gate = GateConfig{GateMode::lifting, 0.05, 0.002, 1.0, 0.0};
  ParticleStore p;
  p.add(0, {0.05 - 3.9e-4, 0.05, 0.01}, 4e-4, 2500.0);  // slightly pressed against the face
  p.set_velocity(0, {0.01, 0.0, 0.0});
  Engine eng(cfg, glass_set(0.5, 0.4, 0.4), std::move(p));
  eng.run(200);
  EXPECT_GT(eng.particles().vz[0], 0.0) << "friction with the rising plate lifts the grain";
}

TEST(DemEvents, LostParticleIsNamedWithTimeAndCause) {
  EngineConfig cfg = free_space(1e-5, 0.01);
  ParticleStore p;
  p.add(0, {0.005, 0.005, 0.005}, 4e-4, 2500.0);
  p.add(41, {0.007, 0.005, 0.009}, 4e-4, 2500.0);
  p.set_velocity(1, {0.0, 0.0, 1.0});
  Engine eng(cfg, glass_set(), std::move(p));
  try {
    eng.run(1000);
    FAIL() << "expected ParticleLostError";
  } catch (const ParticleLostError& e) {
    EXPECT_EQ(e.event().id, 41u);
    EXPECT_GT(e.event().position.z, 0.01);
    EXPECT_GT(e.event().time, 0.0);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("particle 41"), std::string::npos) << msg;
    EXPECT_NE(msg.find("above"), std::string::npos) << msg;
  }
}

// The packing's restore counts the grains at or above its speed threshold (pack_column).
TEST(DemDiagnostics, GrainsFasterThanCountsTheGrainsAtOrAboveASpeed) {
  ParticleStore p;
  p.add(0, {0.01, 0.01, 0.01}, 4e-4, 2500.0);
  p.add(1, {0.02, 0.01, 0.01}, 4e-4, 2500.0);
  p.add(2, {0.03, 0.01, 0.01}, 4e-4, 2500.0);
  p.set_velocity(0, {3e-4, 0.0, 4e-4});  // 5e-4 m/s
  p.set_velocity(1, {0.0, -1e-3, 0.0});  // 1e-3 m/s
  const Engine eng(free_space(1e-5), glass_set(), std::move(p));
  EXPECT_EQ(eng.grains_faster_than(0.0), 3u);     // the grain at rest too: "at or above"
  EXPECT_EQ(eng.grains_faster_than(4.9e-4), 2u);  // 5e-4 and 1e-3
  EXPECT_EQ(eng.grains_faster_than(6e-4), 1u);
  EXPECT_EQ(eng.grains_faster_than(1.1e-3), 0u);
  EXPECT_NEAR(eng.max_speed(), 1e-3, 1e-18);
}

TEST(DemPreflight, RejectsImpossibleAndWarnsOnRiskyTimeSteps) {
  ParticleStore p;
  p.add(0, {0.005, 0.005, 0.005}, 4e-4, 2500.0);
  const MaterialSet set = glass_set();
  const double tr = rayleigh_time(4e-4, glass());
  // pi r sqrt(rho/G) / (0.1631 nu + 0.8766), G = Y/(2(1+nu)) = 1.724e7 Pa
  EXPECT_NEAR(tr, M_PI * 4e-4 * std::sqrt(2500.0 / (5e7 / 2.9)) / (0.1631 * 0.45 + 0.8766), 1e-18);
  EngineConfig cfg = free_space(0.25 * tr, 0.01);
  const Preflight pf = preflight(cfg, set, p);
  EXPECT_TRUE(pf.errors.empty());
  ASSERT_EQ(pf.warnings.size(), 1u);
  EXPECT_NE(pf.warnings[0].find("Rayleigh"), std::string::npos);
  cfg.dt = 2.0 * tr;
  EXPECT_THROW(Engine(cfg, set, p), std::invalid_argument);
  cfg.dt = 1e-7;
  cfg.tank.periodic_y = true;
  cfg.tank.width = 0.0015;  // narrower than twice the cutoff
  EXPECT_THROW(Engine(cfg, set, p), std::invalid_argument);
}

TEST(DemPreflight, TimeStepFromRayleighFraction) {
  ParticleStore p;
  p.add(0, {0.005, 0.005, 0.005}, 4e-4, 2500.0);
  p.add(1, {0.007, 0.005, 0.005}, 3e-4, 2500.0);
  EngineConfig cfg = free_space(1.0, 0.01);  // dt = 1 s would be rejected; the fraction overrides it
  cfg.dt_rayleigh_fraction = 0.1;
  const Engine eng(cfg, glass_set(), p);
  EXPECT_DOUBLE_EQ(eng.config().dt, 0.1 * rayleigh_time(3e-4, glass()));  // smallest grain
  EXPECT_TRUE(eng.warnings().empty());
}
