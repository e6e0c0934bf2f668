// Unit: dem::Engine::exchange_grains (grain_exchange.cpp), a rank's grains changed in place at a migration.
// An engine that gives grains away and takes the same grains back, with their wall histories and the
// touching contacts it lost, continues bitwise as one that only rebuilt its list; the pair filter keeps
// exactly the pairs it names; mismatched input is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>
#include <string>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/engine_state.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

// A column (288 grains on a jittered lattice just looser than touching, just off the floor and the side
// walls) behind a lifting gate, with rolling friction: falling together under gravity, it makes contacts
// between its grains and with the walls. The reorders order each cell's grains by id, as a run
// on ranks does.
EngineConfig column_config() {
  EngineConfig cfg;
  cfg.dt = 2e-6;
  cfg.skin = 1e-4;
  cfg.threads = 1;
  cfg.reorder_every = 3;
  cfg.reorder_ids_within_cells = true;
  cfg.tank = TankConfig{0.03, 0.004, 0.03, false, true, true};
  cfg.gate = GateConfig{GateMode::lifting, 0.0068, 0.002, 1.0, 0.0};
  return cfg;
}

ParticleStore column_particles() {
  ParticleStore p;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> j(-1e-6, 1e-6);
  std::uint32_t id = 0;
  const double r = 4e-4, a = 8.1e-4, gap = 1e-6;  // a lattice of spacing just over d, just off the walls
  for (int k = 0; k < 9; ++k)
    for (int jy = 0; jy < 4; ++jy)
      for (int i = 0; i < 8; ++i) {
        const double y = r + gap + jy * (0.004 - 2.0 * (r + gap)) / 3.0;
        const std::size_t s =
            p.add(id++, {r + gap + a * i + j(rng), y + j(rng), r + gap + a * k + j(rng)}, r, 2500.0);
        p.set_velocity(s, {0.05 + 1e4 * j(rng), 1e4 * j(rng), 1e4 * j(rng)});
      }
  return p;
}

MaterialSet column_materials() {
  return glass_set(0.9, 0.4, 0.4, 0.05);
}

Engine column(int steps) {
  Engine e(column_config(), column_materials(), column_particles());
  e.run(static_cast<std::uint64_t>(steps));
  return e;
}

// The touching list entries of `e` with a grain flagged in `of` (one flag per slot), seen from the lower id.
std::vector<ContactRecord> touching_contacts(const Engine& e, const std::vector<std::uint8_t>& of) {
  std::vector<ContactRecord> out;
  const NeighborList& nl = e.neighbors();
  const ParticleStore& p = e.particles();
  for (std::size_t i = 0; i < nl.rows(); ++i)
    for (std::uint32_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::uint32_t j = nl.neighbor(k);
      if (nl.history_empty(k) || !(of[i] || of[j])) continue;
      ContactHistory h = nl.history(k);
      if (p.id[i] > p.id[j]) {  // seen from the other grain: every value negated
        auto* v = reinterpret_cast<double*>(&h);
        for (std::size_t c = 0; c < kContactHistoryValues; ++c) v[c] = -v[c];
      }
      out.push_back({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]), h});
    }
  return out;
}

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DemGrainExchange, GrainsGivenAwayAndTakenBackContinueAsAnEngineThatRebuilt) {
  Engine a = column(5000);  // 10 ms: the column has fallen together
  Engine b = column(5000);
  const ParticleStore& p = b.particles();
  const std::size_t n = p.size();
  // Every fifth grain leaves and comes back, in reverse order, with its wall histories and its contacts.
  std::vector<std::uint8_t> keep(n, 1), gone(n, 0);
  std::vector<std::uint32_t> gone_slots;
  for (std::size_t s = 0; s < n; ++s)
    if (p.id[s] % 5 == 0) {
      keep[s] = 0;
      gone[s] = 1;
      gone_slots.push_back(static_cast<std::uint32_t>(s));
    }
  ParticleStore back = p;
  back.keep_and_place(gone_slots, gone_slots.size(), ParticleStore{}, {});
  std::vector<std::uint32_t> reversed(gone_slots.size());
  std::iota(reversed.rbegin(), reversed.rend(), 0U);
  back.permute(reversed);
  std::reverse(gone_slots.begin(), gone_slots.end());
  std::vector<ContactHistory> wall;
  std::size_t walls_touched = 0;
  for (const std::uint32_t s : gone_slots)
    for (std::size_t w = 0; w < b.wall_slots(); ++w) {
      wall.push_back(b.wall_history_at(s, w));
      walls_touched += wall.back().empty() ? 0 : 1;
    }
  const std::vector<ContactRecord> contacts = touching_contacts(b, gone);
  ASSERT_GT(walls_touched, 3U) << "the test needs wall histories among the grains that leave";
  ASSERT_GT(contacts.size(), 20U) << "the test needs contacts of the grains that leave";

  b.exchange_grains(keep, {}, back, wall, contacts);
  EXPECT_EQ(b.particles().size(), n);
  EXPECT_EQ(b.particles().id[n - 1], back.id.back()) << "the received grains follow the kept ones";
  a.invalidate_neighbors();
  a.run(400);
  b.run(400);
  EXPECT_EQ(a.particles().id, b.particles().id);
  EXPECT_EQ(a.particles().x, b.particles().x);
  EXPECT_EQ(a.particles().vz, b.particles().vz);
  EXPECT_EQ(a.particles().wy, b.particles().wy);
  EXPECT_EQ(a.particles().fx, b.particles().fx);
  const EngineState sa = a.capture_state(), sb = b.capture_state();
  ASSERT_EQ(sa.nl_history.size(), sb.nl_history.size());
  for (std::size_t k = 0; k < sa.nl_history.size(); ++k)
    ASSERT_EQ(0, std::memcmp(&sa.nl_history[k], &sb.nl_history[k], sizeof(ContactHistory))) << "entry " << k;
}

// Without the returned contacts the same exchange loses their histories, and the run differs: the contacts
// are what carries them.
TEST(DemGrainExchange, WithoutTheirContactsTheReturningGrainsLoseTheirHistories) {
  Engine a = column(5000);
  Engine b = column(5000);
  const ParticleStore& p = b.particles();
  std::vector<std::uint8_t> keep(p.size(), 1);
  std::vector<std::uint32_t> gone_slots;
  for (std::size_t s = 0; s < p.size(); ++s)
    if (p.id[s] % 5 == 0) {
      keep[s] = 0;
      gone_slots.push_back(static_cast<std::uint32_t>(s));
    }
  ParticleStore back = p;
  back.keep_and_place(gone_slots, gone_slots.size(), ParticleStore{}, {});
  std::vector<ContactHistory> wall;
  for (const std::uint32_t s : gone_slots)
    for (std::size_t w = 0; w < b.wall_slots(); ++w) wall.push_back(b.wall_history_at(s, w));
  b.exchange_grains(keep, {}, back, wall, {});
  a.invalidate_neighbors();
  a.run(400);
  b.run(400);
  EXPECT_NE(a.particles().x, b.particles().x);
}

// `pairs_from` keeps the list entries with a flagged grain only; a received grain whose id a kept slot holds
// overwrites that slot.
TEST(DemGrainExchange, ThePairFilterKeepsThePairsOfFlaggedGrainsAndAReceivedCopyReplacesItsSlot) {
  Engine e = column(5000);
  const std::size_t n = e.particles().size();
  std::vector<std::uint8_t> even(n, 0);
  for (std::size_t s = 0; s < n; ++s) even[s] = e.particles().id[s] % 2 == 0 ? 1 : 0;
  const std::size_t expected = touching_contacts(e, even).size();
  // Grain 7 comes back at rest: it replaces its kept copy.
  const std::size_t s7 = e.particles().slot_of(7);
  ParticleStore seven = e.particles();
  seven.keep_and_place({static_cast<std::uint32_t>(s7)}, 1, ParticleStore{}, {});
  seven.set_velocity(0, {0.0, 0.0, 0.0});
  const std::vector<ContactHistory> wall(e.wall_slots());
  e.exchange_grains(std::vector<std::uint8_t>(n, 1), even, seven, wall, {});
  EXPECT_EQ(e.particles().size(), n);
  EXPECT_EQ(e.particles().slot_of(7), s7);
  EXPECT_EQ(e.particles().vx[s7], 0.0);
  const EngineState s = e.capture_state();
  EXPECT_EQ(s.nl_neighbors.size(), expected);
  EXPECT_GT(expected, 10U);
  for (std::size_t i = 0; i + 1 < s.nl_offsets.size(); ++i)
    for (std::uint32_t k = s.nl_offsets[i]; k < s.nl_offsets[i + 1]; ++k)
      EXPECT_TRUE(s.nl_row_ids[i] % 2 == 0 || s.nl_row_ids[s.nl_neighbors[k]] % 2 == 0);
}

TEST(DemGrainExchange, MismatchedInputIsRefused) {
  Engine e = column(10);
  const std::size_t n = e.particles().size();
  const std::vector<std::uint8_t> keep(n, 1);
  ParticleStore two = e.particles();
  two.keep_and_place({0, 0}, 2, ParticleStore{}, {});  // the same grain twice
  const std::vector<ContactHistory> wall2(2 * e.wall_slots());
  EXPECT_NE(error_of([&] {
              e.exchange_grains(std::vector<std::uint8_t>(n - 1, 1), {}, {}, {}, {});
            }).find("keep flags"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              e.exchange_grains(keep, std::vector<std::uint8_t>(3, 1), {}, {}, {});
            }).find("pair flags"),
            std::string::npos);
  EXPECT_NE(error_of([&] { e.exchange_grains(keep, {}, two, {}, {}); }).find("wall histories"),
            std::string::npos);
  EXPECT_NE(error_of([&] { e.exchange_grains(keep, {}, two, wall2, {}); }).find("received twice"),
            std::string::npos);
  EXPECT_EQ(e.particles().size(), n) << "a refused exchange changes nothing";
}

}  // namespace
