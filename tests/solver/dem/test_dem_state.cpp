// Unit: the DEM engine state format (engine_state.hpp). A restored engine continues bitwise as the saved one
// would have (particles, contact and wall histories, Verlet list, rebuild and reorder counters, gate);
// truncated, corrupt, foreign and other-version files are refused with a clear error.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <sstream>

#include "dem_test_util.hpp"
#include "grainflow/solver/dem/engine_state.hpp"

using namespace grainflow::dem;
using namespace grainflow::dem::test;

namespace {

// A small jittered column (288 grains) behind a lifting gate, with rolling friction, in a periodic slab:
// contacts, wall and gate histories, rebuilds and reorders all happen within a few hundred steps.
EngineConfig column_config(int threads) {
  EngineConfig cfg;
  cfg.dt = 2e-6;
  cfg.skin = 1e-4;
  cfg.threads = threads;
  cfg.reorder_every = 3;
  cfg.tank = TankConfig{0.03, 0.004, 0.03, true, true, true};
  cfg.gate = GateConfig{GateMode::lifting, 0.0068, 0.002, 1.0, 0.0};
  return cfg;
}

ParticleStore column_particles() {
  ParticleStore p;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> j(-1e-5, 1e-5);
  std::uint32_t id = 0;
  const double a = 7.96e-4;  // just below d: most neighbours touch
  for (int k = 0; k < 9; ++k)
    for (int jy = 0; jy < 4; ++jy)
      for (int i = 0; i < 8; ++i) {
        const std::size_t s =
            p.add(id++, {a * (i + 0.5) + j(rng), 0.001 * (jy + 0.5) + j(rng), a * (k + 0.5) + j(rng)}, 4e-4,
                  2500.0);
        p.set_velocity(s, {0.2 + 1e4 * j(rng), 1e4 * j(rng), 1e4 * j(rng)});
      }
  return p;
}

Engine column(int threads, int steps) {
  Engine e(column_config(threads), glass_set(0.9, 0.4, 0.4, 0.05), column_particles());
  e.run(static_cast<std::uint64_t>(steps));
  return e;
}

// An engine built from the state's grains and restored from it (how a resumed run does it).
Engine restored(const EngineState& s, int threads) {
  Engine e(column_config(threads), glass_set(0.9, 0.4, 0.4, 0.05), s.particles);
  e.restore_state(s);
  return e;
}

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DemState, RestoredEngineContinuesBitwiseLikeTheOriginal) {
  Engine a = column(2, 300);
  const EngineState saved = a.capture_state();
  ASSERT_GT(saved.stats.rebuilds, 1u) << "the test needs rebuilds before the save";
  ASSERT_GT(saved.stats.reorders, 1u);
  std::size_t touching = 0;
  for (auto t : saved.nl_touching) touching += t;
  ASSERT_GT(touching, 10u) << "the test needs contact history";

  Engine b = restored(decode_engine_state(encode_engine_state(saved)), 2);
  EXPECT_EQ(encode_engine_state(b.capture_state()), encode_engine_state(saved));
  a.run(300);
  b.run(300);
  EXPECT_GT(a.stats().rebuilds, saved.stats.rebuilds) << "rebuilds happen after the restore too";
  EXPECT_EQ(a.time(), b.time());
  // The whole state, byte for byte: particles, contact history, list, reference positions, counters.
  EXPECT_EQ(encode_engine_state(a.capture_state()), encode_engine_state(b.capture_state()));
}

TEST(DemState, WithoutTheContactHistoryTheRunWouldDiverge) {
  // Guards the test above against passing trivially: dropping the tangential history changes the result.
  Engine a = column(1, 400);
  EngineState s = a.capture_state();
  for (auto& h : s.nl_history) h.clear();
  Engine b = restored(s, 1);
  a.run(300);
  b.run(300);
  EXPECT_NE(encode_engine_state(a.capture_state()), encode_engine_state(b.capture_state()));
}

TEST(DemState, StreamRoundTripAndRefusalOfAnotherEngine) {
  Engine a = column(1, 200);
  std::stringstream buffer;
  a.save_state(buffer);
  Engine b(column_config(1), glass_set(0.9, 0.4, 0.4, 0.05), a.particles());
  b.restore_state(buffer);
  EXPECT_EQ(encode_engine_state(a.capture_state()), encode_engine_state(b.capture_state()));

  // Another grain count, or another dt: a clear refusal, not a crash.
  ParticleStore fewer;
  for (std::uint32_t i = 0; i < 3; ++i) fewer.add(i, {0.002 * (i + 1), 0.001, 0.002}, 4e-4, 2500.0);
  Engine c(column_config(1), glass_set(0.9, 0.4, 0.4, 0.05), fewer);
  EXPECT_NE(error_of([&] { c.restore_state(a.capture_state()); }).find("288 particles"), std::string::npos);
  EngineConfig other = column_config(1);
  other.dt = 1e-6;
  Engine d(other, glass_set(0.9, 0.4, 0.4, 0.05), a.particles());
  EXPECT_NE(error_of([&] { d.restore_state(a.capture_state()); }).find("dt"), std::string::npos);
}

TEST(DemState, TruncatedCorruptForeignAndOtherVersionFilesAreRefused) {
  const std::string bytes = encode_engine_state(column(1, 50).capture_state());
  for (std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{12}, std::size_t{30}, bytes.size() / 2,
                           bytes.size() - 1}) {
    const std::string msg = error_of([&] { decode_engine_state(bytes.substr(0, keep), "state.bin"); });
    EXPECT_TRUE(msg.find("truncated") != std::string::npos || msg.find("bad magic") != std::string::npos)
        << keep << ": " << msg;
    EXPECT_NE(msg.find("state.bin"), std::string::npos) << msg;
  }
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  EXPECT_NE(error_of([&] { decode_engine_state(flipped, "s"); }).find("checksum"), std::string::npos);

  // another version (here the next one) is refused, naming it
  std::string other = bytes;
  const std::uint32_t next = kEngineStateVersion + 1;
  std::memcpy(other.data() + 8, &next, sizeof next);
  EXPECT_NE(error_of([&] { decode_engine_state(other, "s"); }).find("version " + std::to_string(next)),
            std::string::npos);

  EXPECT_NE(
      error_of([&] { decode_engine_state("GFCKPT01 is a checkpoint, not a state", "s"); }).find("bad magic"),
      std::string::npos);
  EXPECT_THROW(decode_engine_state(bytes + "x", "s"), StateFormatError);
  std::istringstream empty;
  EXPECT_THROW(read_engine_state(empty), StateFormatError);
}

// The records' layout comes from the law's parts (contact_history.hpp) and is written before them: a state
// whose history holds other values (another build's parts) is refused, naming both layouts.
TEST(DemState, AStateWithAnotherContactHistoryLayoutIsRefusedByName) {
  static_assert(kContactHistoryValues == ShearHistory::kSize + RollHistory::kSize);
  static_assert(history_offset<MindlinTangential>() == 0);
  static_assert(history_offset<Epsd2Rolling>() == ShearHistory::kSize);
  EXPECT_EQ(contact_history_names()[0], "shear_x");
  EXPECT_EQ(contact_history_names()[kContactHistoryValues - 1], "roll_z");

  const std::string bytes = encode_engine_state(column(1, 50).capture_state());
  const std::string_view magic("GFDEMST1", 8);
  std::string payload(unseal_state(bytes, magic, kEngineStateVersion, "s", "DEM engine state"));
  const std::string layout = "shear_x shear_y shear_z roll_x roll_y roll_z";
  const std::size_t at = payload.find(layout);
  ASSERT_NE(at, std::string::npos) << "the layout is written in the payload";
  payload.replace(at, 6, "plast_");  // same length: only the names differ
  const std::string other = seal_state(magic, kEngineStateVersion, payload);
  const std::string msg = error_of([&] { decode_engine_state(other, "s"); });
  EXPECT_NE(msg.find("plast_x"), std::string::npos) << msg;
  EXPECT_NE(msg.find(layout), std::string::npos) << msg;
}

// The rolling torques are stored only once some mu_r > 0 (the kernel without rolling friction never touches
// them); switched on mid-run they start from zero, switched off again they are kept, and the restart format
// (combined 48-byte records) carries them through a save and restore bitwise.
TEST(DemState, RollingHistoryIsStoredOnlyWithRollingFriction) {
  auto any_roll = [](const std::vector<ContactHistory>& v) {
    for (const ContactHistory& h : v)
      if (h.roll[0] != 0.0 || h.roll[1] != 0.0 || h.roll[2] != 0.0) return true;
    return false;
  };
  Engine a(column_config(1), glass_set(0.9, 0.4, 0.4, 0.0), column_particles());
  a.run(200);
  EXPECT_FALSE(a.neighbors().has_rolling_history());
  const std::size_t bytes_without = a.memory_bytes();
  const EngineState off = a.capture_state();
  EXPECT_FALSE(any_roll(off.nl_history));
  EXPECT_FALSE(any_roll(off.wall_history));

  a.set_materials(glass_set(0.9, 0.4, 0.4, 0.05));
  EXPECT_TRUE(a.neighbors().has_rolling_history());
  EXPECT_GT(a.memory_bytes(), bytes_without);
  a.run(200);
  EXPECT_TRUE(any_roll(a.capture_state().nl_history));

  a.set_materials(glass_set(0.9, 0.4, 0.4, 0.0));
  a.run(2);  // contacts in this young column last a few tens of steps: save while some still hold a torque
  const EngineState saved = a.capture_state();
  ASSERT_TRUE(any_roll(saved.nl_history)) << "the test needs torques kept after mu_r is switched off";
  Engine b(column_config(1), glass_set(0.9, 0.4, 0.4, 0.0), saved.particles);
  EXPECT_FALSE(b.neighbors().has_rolling_history());
  b.restore_state(saved);
  EXPECT_TRUE(b.neighbors().has_rolling_history()) << "a state with torques restores them";
  EXPECT_EQ(encode_engine_state(b.capture_state()), encode_engine_state(saved));
  for (Engine* e : {&a, &b}) {
    e->run(100);
    e->set_materials(glass_set(0.9, 0.4, 0.4, 0.05));  // the kept torques act again
    e->run(100);
  }
  EXPECT_EQ(encode_engine_state(a.capture_state()), encode_engine_state(b.capture_state()));
}

}  // namespace

// Within run() the force loop leaves the next step's body forces in the force arrays (engine.cpp, fused
// drift). A grain lost in the middle of a run() must not leave that mark behind: an engine restored after the
// error continues bitwise like a fresh engine restored from the same state.
TEST(DemState, RestoreAfterALostGrainContinuesLikeAFreshEngine) {
  ParticleStore grains = column_particles();
  const std::size_t flier = grains.add(1000, {0.02, 0.002, 0.028}, 4e-4, 2500.0);
  grains.set_velocity(flier, {0.0, 0.0, 2.0});  // leaves the top (z = 0.03) after ~500 steps
  Engine a(column_config(1), glass_set(0.9, 0.4, 0.4, 0.05), grains);
  a.run(50);
  const EngineState saved = a.capture_state();
  std::size_t in_contact = 0;  // grains whose saved force is more than their weight: the restored forces
  for (std::size_t i = 0; i < saved.particles.size(); ++i)  // differ from the body forces
    in_contact += saved.particles.fz[i] != saved.particles.mass[i] * -9.81 ? 1 : 0;
  EXPECT_GT(in_contact, 100u);
  EXPECT_THROW(a.run(2000), ParticleLostError);
  a.restore_state(saved);
  a.run(20);
  Engine b = restored(saved, 1);
  b.run(20);
  const ParticleStore &p = a.particles(), &q = b.particles();
  for (const auto& [u, v] : {std::pair{&p.x, &q.x}, {&p.vx, &q.vx}, {&p.vz, &q.vz}, {&p.fz, &q.fz}})
    EXPECT_EQ(std::memcmp(u->data(), v->data(), u->size() * sizeof(double)), 0);
}
